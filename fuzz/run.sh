#!/usr/bin/env bash
# Runs each fuzz target for a number of executions (default 1 000 000) and prints, per target,
# the executions, wall time, executions per second and crashes; exits non-zero if any target
# crashed (or timed out, or ran out of memory). See docs/fuzzing.md.
#
#   fuzz/run.sh [RUNS] [TARGET...]        e.g. fuzz/run.sh 20000 fsw_bus
#   FUZZ_MAX_TIME=30 fuzz/run.sh 20000    also stop each target after 30 s
#   FUZZ_SANITIZER=address fuzz/run.sh    build with AddressSanitizer (nightly only; default none)
#
# Each target starts from its committed inputs (fuzz/corpus/<target>, fuzz/seeds/<target>,
# fuzz/regressions/<target>; for `scenario` also scenarios/*.toml) and writes new inputs to
# fuzz/corpus-work/<target> (not committed; `fuzz/run.sh cmin` merges it into the committed
# corpus: `cargo fuzz cmin`, inputs over 4 KiB dropped, the seeds' coverage left out). Crash
# inputs go to fuzz/artifacts/<target>/.
# Works from a fresh clone: installs cargo-fuzz if missing; uses the nightly toolchain if there
# is one, else the stable one with RUSTC_BOOTSTRAP=1 (libFuzzer's coverage flags need nightly
# features).
set -euo pipefail
cd "$(dirname "$0")"

if ! command -v cargo-fuzz >/dev/null 2>&1; then
    echo "== installing cargo-fuzz"
    cargo install cargo-fuzz --locked
fi
if rustup run nightly rustc --version >/dev/null 2>&1; then
    fuzz=(cargo +nightly fuzz)
else
    echo "(no nightly toolchain: stable with RUSTC_BOOTSTRAP=1)"
    export RUSTC_BOOTSTRAP=1
    fuzz=(cargo fuzz)
fi
# cargo-fuzz finds its binaries under fuzz/target; a CARGO_TARGET_DIR from outside would move them.
unset CARGO_TARGET_DIR
# Debug assertions and overflow checks on (-a): an overflowing time tag is a finding.
build_flags=(-a -s "${FUZZ_SANITIZER:-none}")

mode=run
if [[ "${1:-}" == cmin ]]; then
    mode=cmin
    shift
    runs=0
else
    runs=${1:-1000000}
    shift || true
fi
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(scenario fsw_bus)

if [[ $mode == cmin ]]; then
    # 1. `cargo fuzz cmin` over the committed corpus and corpus-work together; 2. inputs over
    # FUZZ_CORPUS_MAX_BYTES (default 4096) dropped, and what the seeds and regressions already
    # cover left out (they are always read beside the corpus), by libFuzzer's -merge=1.
    max_bytes=${FUZZ_CORPUS_MAX_BYTES:-4096}
    "${fuzz[@]}" build "${build_flags[@]}"
    for t in "${targets[@]}"; do
        mkdir -p "corpus/$t"
        if [[ -d "corpus-work/$t" ]]; then cp -n "corpus-work/$t"/* "corpus/$t"/ 2>/dev/null || true; fi
        "${fuzz[@]}" cmin "${build_flags[@]}" "$t" "corpus/$t" -- -max_len=16384 -timeout=60
        find "corpus/$t" -type f -size +"${max_bytes}"c -delete
        out=$(mktemp -d)
        base=("seeds/$t"/* "regressions/$t"/*)
        [[ "$t" == scenario ]] && base+=(../scenarios/*.toml)
        cp "${base[@]}" "$out"/
        "target/x86_64-unknown-linux-gnu/release/$t" -merge=1 -max_len=16384 -timeout=60 "$out" "corpus/$t" 2>&1 | grep 'MERGE-OUTER: [0-9]* new'
        for b in "${base[@]}"; do rm -f "$out/$(basename "$b")"; done
        rm -rf "corpus/$t" && mkdir -p "corpus/$t" && cp "$out"/* "corpus/$t"/ && rm -rf "$out"
        # Inputs that picked up a machine path or a team-document name from the binary's
        # comparison dictionary are dropped (crates/cli/tests/self_contained.rs).
        grep -l -a -E 'SPEC[ ]§|SPEC[.]md|domain[.]md|[.][.]/shared|/wor[k]/|/hom[e]/|/roo[t]/|/User[s]/' "corpus/$t"/* 2>/dev/null | xargs -r rm -f
        echo "$t: corpus $(ls "corpus/$t" | wc -l) files, $(du -sb "corpus/$t" | cut -f1) bytes"
    done
    exit 0
fi

echo "== building the fuzz targets (${fuzz[*]} build ${build_flags[*]})"
"${fuzz[@]}" build "${build_flags[@]}"

failed=0
summary=()
for t in "${targets[@]}"; do
    mkdir -p "corpus-work/$t" "artifacts/$t"
    dirs=("corpus-work/$t")
    for d in "corpus/$t" "seeds/$t" "regressions/$t"; do [[ -d "$d" ]] && dirs+=("$d"); done
    [[ "$t" == scenario ]] && dirs+=(../scenarios)
    opts=(-runs="$runs" -max_len=16384 -timeout=60 -print_final_stats=1 -artifact_prefix="artifacts/$t/")
    [[ -n "${FUZZ_MAX_TIME:-}" ]] && opts+=(-max_total_time="$FUZZ_MAX_TIME")
    before=$(ls "artifacts/$t" | wc -l)
    log="artifacts/$t.log"
    echo "== fuzzing $t (${opts[*]})"
    start=$(date +%s.%N)
    rc=0
    "${fuzz[@]}" run "${build_flags[@]}" "$t" "${dirs[@]}" -- "${opts[@]}" >"$log" 2>&1 || rc=$?
    end=$(date +%s.%N)
    after=$(ls "artifacts/$t" | wc -l)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    execs=${execs:-0}
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    fuzz_s=$(sed -n 's/^Done [0-9]* runs in \([0-9]*\) second.*/\1/p' "$log" | tail -1)
    crashes=$((after - before))
    line=$(awk -v t="$t" -v n="$execs" -v a="$start" -v b="$end" -v c="$crashes" -v rc="$rc" \
        -v r="${rate:-0}" -v f="${fuzz_s:-?}" -v k="$(ls "corpus/$t" 2>/dev/null | wc -l)" \
        'BEGIN { printf "%s: %d executions, %s s fuzzing (%.1f s with the build check), %d exec/s, %d crash(es), exit %d; committed corpus %d files", t, n, f, b - a, r, c, rc, k }')
    echo "$line"
    summary+=("$line")
    if [[ $rc -ne 0 || $crashes -ne 0 ]]; then
        failed=1
        echo "-- $t failed; the end of $log:"
        tail -40 "$log"
        ls "artifacts/$t"
    fi
done
echo "== fuzz summary"
printf '%s\n' "${summary[@]}"
exit $failed
