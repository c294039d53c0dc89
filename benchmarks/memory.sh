#!/usr/bin/env bash
# Peak memory and loop time of `nadir run`, two builds interleaved.
#
#   benchmarks/memory.sh BEFORE_BIN AFTER_BIN [REPEATS]
#
# For each build, REPEATS times (default 5), alternating before/after:
#   * the default 15-orbit run with figures and the comparison run: peak RSS
#     (GNU time's %M) and whole-process wall time;
#   * the same with --no-compare --no-figures: the loop time (`wall_time_s`
#     of summary.json) and peak RSS;
# then, once per build, the 150-orbit run (`--set duration.orbits=150`) with
# and without the comparison run (figures on): peak RSS.
# Prints one line per run: build, case, peak RSS (KiB), wall_time_s, process wall (s).
# Needs /usr/bin/time (GNU time) and python3. Output directories go to a
# temporary directory that is removed at the end.
set -euo pipefail
if [ $# -lt 2 ]; then
    sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
    exit 1
fi
before=$1
after=$2
repeats=${3:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

one() { # label bin case args...
    local label=$1 bin=$2 case=$3
    shift 3
    local out="$tmp/$label-$case"
    /usr/bin/time -f '%M %e' -o "$tmp/time" "$bin" run --out "$out" "$@" >/dev/null
    read -r rss wall <"$tmp/time"
    local loop
    loop=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_time_s"])' "$out/summary.json")
    printf '%-6s %-22s rss_kib=%-7s wall_time_s=%-8.3f process_s=%s\n' "$label" "$case" "$rss" "$loop" "$wall"
    rm -rf "$out"
}

echo "# $(date -u +%FT%TZ) load: $(cut -d' ' -f1-3 /proc/loadavg)"
for i in $(seq "$repeats"); do
    for b in before after; do
        bin=$before
        [ "$b" = after ] && bin=$after
        one "$b" "$bin" default
        one "$b" "$bin" default-nocompare-nofig --no-compare --no-figures
    done
done
for b in before after; do
    bin=$before
    [ "$b" = after ] && bin=$after
    one "$b" "$bin" 150orbits --set duration.orbits=150
    one "$b" "$bin" 150orbits-nocompare --set duration.orbits=150 --no-compare
done
echo "# $(date -u +%FT%TZ) load: $(cut -d' ' -f1-3 /proc/loadavg)"
