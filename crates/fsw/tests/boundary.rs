//! The flight-software boundary, enforced (ARCHITECTURE.md "nadir-fsw"):
//! * its normal dependency tree holds no truth or simulation crate, no RNG and no hifitime;
//! * it builds as `#![no_std]` with `--no-default-features`.

use serde_json::Value;
use std::collections::{BTreeSet, HashMap};
use std::process::Command;

const FORBIDDEN: &[&str] = &[
    "nadir-truth",
    "nadir-sim",
    "nadir",
    "rand",
    "rand_core",
    "rand_pcg",
    "rand_distr",
    "hifitime",
    "getrandom",
];

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

#[test]
fn fsw_dependency_tree_has_no_truth_sim_or_rng_crate() {
    let out = Command::new(cargo())
        .args(["metadata", "--format-version", "1", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).unwrap();
    let names: HashMap<String, String> = meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["id"].as_str().unwrap().to_string(),
                p["name"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let nodes: HashMap<String, &Value> = meta["resolve"]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| (n["id"].as_str().unwrap().to_string(), n))
        .collect();
    let root = names
        .iter()
        .find(|(_, n)| n.as_str() == "nadir-fsw")
        .map(|(id, _)| id.clone())
        .expect("nadir-fsw in metadata");
    // Walk normal (non-dev, non-build) dependencies only.
    let mut seen = BTreeSet::new();
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        if !seen.insert(id.clone()) {
            continue;
        }
        for dep in nodes[&id]["deps"].as_array().unwrap() {
            let normal = dep["dep_kinds"]
                .as_array()
                .unwrap()
                .iter()
                .any(|k| k["kind"].is_null());
            if normal {
                stack.push(dep["pkg"].as_str().unwrap().to_string());
            }
        }
    }
    let tree: BTreeSet<&str> = seen.iter().map(|id| names[id].as_str()).collect();
    for f in FORBIDDEN {
        assert!(
            !tree.contains(f),
            "nadir-fsw depends (transitively) on forbidden crate `{f}`: {tree:?}"
        );
    }
    assert!(
        tree.contains("nalgebra") && tree.contains("nadir-interfaces"),
        "{tree:?}"
    );
}

#[test]
fn fsw_builds_no_std() {
    let target = format!("{}/../../target/nostd-check", env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(cargo())
        .args([
            "build",
            "-p",
            "nadir-fsw",
            "--no-default-features",
            "--offline",
            "--target-dir",
            &target,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo build runs");
    assert!(
        out.status.success(),
        "no_std build failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The crate root really is no_std without the std feature.
    let lib = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/lib.rs")).unwrap();
    assert!(lib.contains("#![cfg_attr(not(feature = \"std\"), no_std)]"));
}
