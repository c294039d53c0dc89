#!/usr/bin/env python3
"""Checks the Kubernetes manifests as far as this machine allows, without a cluster:

1. each manifest against the Kubernetes OpenAPI schema of its kind
   (kubernetes-validate, which ships the schemas: no network), strict (no unknown fields);
2. the Indexed Job's container command, run here for every completion index with
   JOB_COMPLETION_INDEX set as the Job controller sets it, and the merge Job's command
   after them, with /campaign replaced by a scratch folder; the merged summary must
   equal the unsharded campaign's apart from its timing fields.

Not tested: the image build, scheduling, the volume, retries by the controller.

    NADIR=target/release/nadir python examples/k8s/check.py [RUNS]
"""

import json
import os
import subprocess
import sys
import tempfile

import kubernetes_validate
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
K8S_VERSION = "1.31"  # backoffLimitPerIndex is beta from 1.29 and GA in 1.33
SHORT = ["duration.orbits=0.3", "output.steady_state_start_s=1200", "control.filter_in_loop_after_s=1000"]


def load(name):
    with open(os.path.join(HERE, name)) as f:
        return yaml.safe_load(f)


def validate(name):
    doc = load(name)
    kubernetes_validate.validate(doc, K8S_VERSION, strict=True)
    print(f"k8s check: {name}: valid {doc['kind']} against the Kubernetes {K8S_VERSION} schema (strict)")
    return doc


def command(doc, scratch, nadir, runs, env_extra):
    c = doc["spec"]["template"]["spec"]["containers"][0]
    script = c["args"][0].replace("/campaign", scratch).replace("exec nadir ", f"exec {nadir} ")
    env = dict(os.environ)
    env.update({e["name"]: e["value"] for e in c.get("env", [])})
    env.update(env_extra)
    if "RUNS" in env_extra or "RUNS" in env:
        env["RUNS"] = str(runs)
    # The short scenario of CI: the manifest's command with the overrides appended.
    sets = " ".join(f"--set {s}" for s in SHORT) if " mc " in script else ""
    return c["command"] + [f"{script} {sets}"], env


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in ("timing", "wall_time_s")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def main():
    nadir = os.environ.get("NADIR", "nadir")
    if os.sep in nadir:
        nadir = os.path.abspath(nadir)
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    job = validate("mc-indexed-job.yaml")
    # The schema check can fail: a misspelt field is refused.
    bad = json.loads(json.dumps(job))
    bad["spec"]["completionsMode"] = bad["spec"].pop("completionMode")
    try:
        kubernetes_validate.validate(bad, K8S_VERSION, strict=True)
        raise SystemExit("k8s check: a misspelt field passed the schema check")
    except kubernetes_validate.ValidationError:
        pass
    merge = validate("merge-job.yaml")
    validate("pvc.yaml")
    assert job["spec"]["completionMode"] == "Indexed"
    n = job["spec"]["completions"]
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(n):
            cmd, env = command(job, scratch, nadir, runs, {"JOB_COMPLETION_INDEX": str(k)})
            subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
        cmd, env = command(merge, scratch, nadir, runs, {})
        subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL)
        whole = os.path.join(scratch, "whole")
        subprocess.run([nadir, "mc", "--runs", str(runs)] + sum([["--set", s] for s in SHORT], [])
                       + ["--out", whole], check=True, stdout=subprocess.DEVNULL)
        a = strip(json.load(open(os.path.join(scratch, "merged", "mc_summary.json"))))
        b = strip(json.load(open(os.path.join(whole, "mc_summary.json"))))
        assert a == b, "the merged summary differs from the unsharded campaign's"
    print(f"k8s check: the Indexed Job's {n} pods' commands and the merge, run here: "
          f"{runs} runs merged = the unsharded campaign (apart from timing)")


if __name__ == "__main__":
    main()
