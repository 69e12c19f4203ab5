#!/usr/bin/env bash
# crates/pneu-py/tools/typecheck.sh PYTHON - static checks of the installed
# `pneu` package (run by scripts/python-test.sh after the tests):
#
# 1. mypy --strict on the ```python snippets of README.md and
#    crates/pneu-py/README.md (tools/readme_snippets.py; a block after
#    `<!-- mypy: skip -->` is left out) and on crates/pneu-py/bench/*.py;
# 2. python -m mypy.stubtest pneu._pneu: the hand-kept stubs against the
#    native module (tools/stubtest-allowlist.txt: what a stub cannot say);
# 3. ruff check on the package's Python sources, tests and tools.
#
# PYTHON is an interpreter whose environment has pneu installed; mypy and
# ruff are pip-installed into it (PNEU_PIP_FLAGS are passed to pip).
# Runs from a scratch directory, so `import pneu` is the installed package.
set -euo pipefail

PY="${1:?usage: typecheck.sh PYTHON}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PKG="$(dirname "$HERE")"
ROOT="$(cd "$PKG/../.." && pwd)"

"$PY" -m pip install --quiet --progress-bar off ${PNEU_PIP_FLAGS:-} mypy ruff
"$PY" -m mypy --version
"$PY" -m ruff --version

SCRATCH="$(mktemp -d)"
trap 'rm -rf "$SCRATCH"' EXIT
status=0

echo "-- mypy --strict: README snippets and bench scripts"
readmes=()
for f in README.md crates/pneu-py/README.md; do
  [ -f "$ROOT/$f" ] && readmes+=("$f")
done
(cd "$ROOT" && "$PY" "$HERE/readme_snippets.py" "$SCRATCH/snippets" "${readmes[@]}")
(cd "$SCRATCH" && "$PY" -m mypy --strict --cache-dir "$SCRATCH/.mypy_cache" \
  snippets/*.py "$PKG"/bench/*.py) || status=1

echo "-- stubtest pneu._pneu"
(cd "$SCRATCH" && "$PY" -m mypy.stubtest pneu._pneu \
  --allowlist "$HERE/stubtest-allowlist.txt") || status=1

echo "-- ruff check"
"$PY" -m ruff check --no-cache "$PKG/python" "$PKG/tests" "$PKG/tools" "$PKG/bench" || status=1

exit "$status"
