#!/usr/bin/env bash
# Reproducible speed comparison of nadir with Basilisk on the paper's Table 1 scenario.
#
#   benchmarks/basilisk_compare.sh [--orbits N] [--repeat R] [--skip-build] [--skip-nadir] ...
#
# 1. makes a virtual environment (default benchmarks/.venv; override with BENCH_VENV=dir) and
#    installs bsk==2.12.1 and numpy from PyPI into it (once; reused when the version matches);
# 2. runs benchmarks/compare.py with that Python, which runs benchmarks/basilisk_table1.py and
#    `cargo build --release` + `target/release/nadir run --set duration.orbits=N --out <tmp>`,
#    prints the table and writes benchmarks/results/<UTC date>-<host>.json.
# All options are passed to compare.py (`--help` lists them). Exit: 0 both halves measured,
# 2 only one of them (the message says why), 1 nothing measured.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="${BENCH_VENV:-$HERE/.venv}"
BSK_VERSION="2.12.1"
PYTHON_FOR_VENV="${BENCH_PYTHON:-python3}"

if ! "$VENV/bin/python" -c "import Basilisk, sys; sys.exit(0 if Basilisk.__version__ == '$BSK_VERSION' else 1)" 2>/dev/null; then
    echo "setting up $VENV with bsk==$BSK_VERSION (one-time) ..." >&2
    "$PYTHON_FOR_VENV" -m venv "$VENV"
    "$VENV/bin/python" -m pip install --quiet --upgrade pip
    "$VENV/bin/python" -m pip install --quiet "bsk==$BSK_VERSION" numpy
    "$VENV/bin/python" -c "import Basilisk; print('bsk', Basilisk.__version__, 'installed')" >&2
fi

exec "$VENV/bin/python" -u "$HERE/compare.py" --python "$VENV/bin/python" "$@"
