//! LinCov (docs/model.md#lincov) against the flight software's own
//! covariance, a closed form, and a Monte Carlo of the full nonlinear
//! simulation.

use nadir_sim::lincov::{self, engine, model};
use nadir_sim::scenario;

fn load(files: &[&str], set: &[&str]) -> scenario::Scenario {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");
    let paths: Vec<std::path::PathBuf> =
        files.iter().map(|f| format!("{root}{f}").into()).collect();
    let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    let s = scenario::load_layers(&paths, &set).expect("scenario");
    nadir_sim::run::ground::prepare(&s).expect("ground")
}

#[test]
fn smoke_paper_and_realistic() {
    for f in ["scenarios/paper.toml", "scenarios/realistic.toml"] {
        let scn = load(&[f], &[]);
        let r = lincov::run(&scn).expect("lincov");
        eprintln!(
            "{f}: {} s, blocks {:?}, dss {}",
            r.wall_time_s, r.block_sizes, r.dss_updates
        );
        for (n, ax) in &r.steady {
            eprintln!("  {n}: {:?}", ax.map(|a| (a.mean, a.sigma)));
        }
    }
}
