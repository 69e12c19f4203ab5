#!/usr/bin/env bash
# scripts/python-test.sh - build the `pneu` Python package and run its tests
# in a fresh virtual environment.
#
#   scripts/python-test.sh [extra pytest arguments]
#
# 1. Creates a fresh virtual environment (default target/py-venv; set
#    PNEU_PY_VENV to put it elsewhere) with `python3 -m venv` (PYTHON picks
#    the interpreter, default python3).
# 2. pip installs maturin, pytest, matplotlib, numpy and dask[distributed]
#    (for the pneu.cluster test) from PyPI.
# 3. `pip install ./crates/pneu-py`: pip runs maturin (PEP 517), which builds
#    the extension in release mode with cargo (crates from crates.io; the
#    workspace's target/ directory is reused, so a second run is quick).
# 4. Builds the Rust CLI (`cargo build --release --bin pneu`): the parity
#    tests run `cargo run --release -q -- --scenario sine-0.25 ...` and
#    compare its JSON with pneu.simulate().
# 5. Runs pytest on crates/pneu-py/tests from outside the source tree, so
#    the tests import the installed package.
#
# Needs: python3 (>= 3.9, with the venv module), cargo, network access to
# PyPI and crates.io. Exit status: non-zero if any step or test fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PYTHON="${PYTHON:-python3}"
VENV="${PNEU_PY_VENV:-$ROOT/target/py-venv}"

say() { printf '\n==== %s ====\n' "$*"; }
die() { printf 'python-test.sh: %s\n' "$*" >&2; exit 1; }
now() { date +%s; }

command -v "$PYTHON" >/dev/null || die "$PYTHON not found (set PYTHON=/path/to/python3)"
command -v cargo >/dev/null || die "cargo not found (install Rust with rustup first)"
"$PYTHON" - <<'EOF' || die "Python >= 3.9 is required"
import sys
sys.exit(0 if sys.version_info >= (3, 9) else 1)
EOF

t0=$(now)
say "fresh virtual environment: $VENV"
rm -rf "$VENV"
mkdir -p "$(dirname "$VENV")"
if ! "$PYTHON" -m venv "$VENV" 2>/dev/null; then
  # Debian without python3-venv: fall back to virtualenv from PyPI.
  rm -rf "$VENV"
  "$PYTHON" -m pip install --user --quiet virtualenv \
    || die "cannot create a virtual environment (install python3-venv, or pip install virtualenv)"
  "$PYTHON" -m virtualenv --quiet "$VENV"
fi
PY="$VENV/bin/python"
[ -x "$PY" ] || PY="$VENV/Scripts/python.exe"   # Windows layout
"$PY" -m pip install --quiet --upgrade pip
"$PY" -m pip install --quiet "maturin>=1.9.4,<2" pytest matplotlib numpy "dask[distributed]"
"$PY" -m pip --version
"$PY" -c 'import maturin, numpy, matplotlib, pytest, distributed; print("numpy", numpy.__version__, "matplotlib", matplotlib.__version__, "pytest", pytest.__version__, "distributed", distributed.__version__)'
"$PY" -m maturin --version 2>/dev/null || true
t1=$(now)

say "pip install ./crates/pneu-py (maturin, release build)"
"$PY" -m pip install --progress-bar off ${PNEU_PIP_FLAGS:-} "$ROOT/crates/pneu-py"
t2=$(now)

say "the Rust CLI (for the parity tests)"
(cd "$ROOT" && cargo build --release --bin pneu)
t3=$(now)

say "pytest crates/pneu-py/tests"
# Run from a scratch directory: `import pneu` must find the installed
# package, not the source tree.
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
"$PY" -c 'import pneu, sys; print("pneu", pneu.__version__, "from", pneu.__file__); sys.exit(0 if "site-packages" in pneu.__file__ else 1)' \
  || die "pneu was not imported from the virtual environment"
MPLBACKEND=Agg "$PY" -m pytest -p no:cacheprovider -q \
  --rootdir "$ROOT/crates/pneu-py" -c "$ROOT/crates/pneu-py/pyproject.toml" \
  "$ROOT/crates/pneu-py/tests" "$@"
t4=$(now)

say "done"
printf 'venv + tools %ss, package build %ss, CLI build %ss, tests %ss\n' \
  $((t1 - t0)) $((t2 - t1)) $((t3 - t2)) $((t4 - t3))
