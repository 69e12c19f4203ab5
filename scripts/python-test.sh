#!/usr/bin/env bash
# scripts/python-test.sh - build the two abi3 wheels of the `pneu` Python
# package and test them on the oldest and the newest CPython found.
#
#   scripts/python-test.sh [extra pytest arguments]
#
# 1. Finds the interpreters: CPython 3.9 ... 3.14 on PATH (python3.X) or
#    under pyenv ($PYENV_ROOT/versions/3.X.*, default ~/.pyenv); the oldest
#    and the newest of them are tested. With none of those, python3 alone
#    (the script says so). PYTHON=/path/to/python tests that one only.
# 2. A build environment (target/py-venv-build) with maturin builds each
#    wheel once: `maturin build` of crates/pneu-py, with the `dist` profile
#    that crates/pneu-py/pyproject.toml names (fat LTO, what `pip install`
#    builds too; not `--release`, which would override it), and a stable-ABI
#    feature (crates/pneu-py/Cargo.toml):
#      --features abi3-py39  -> pneu-<version>-cp39-abi3-<platform>.whl, one
#                               wheel for every CPython >= 3.9;
#      --features abi3-py310 -> pneu-<version>-cp310-abi3-<platform>.whl, for
#                               CPython >= 3.10, whose methods use vectorcall
#                               (less call overhead); pip prefers it where
#                               both are offered. Built when the newest
#                               interpreter is >= 3.10.
# 3. Fresh virtual environments (PNEU_PY_VENV, default target/py-venv, gets
#    the suffix -3.X, or -3.X-cp39 for the cp39 wheel on an interpreter the
#    cp310 wheel also serves): pip installs a wheel, pytest, matplotlib,
#    dask[distributed], tqdm, pandas, xarray, control, pyarrow and scipy,
#    then runs the tests from outside the source tree (so they import the
#    installed package). Tested: the cp39 wheel on the oldest and on the
#    newest interpreter, the cp310 wheel on the newest (its environment,
#    target/py-venv-3.X, is the one the benches and the static checks use).
#    PNEU_PY_OLDEST=skip builds the oldest's environment and imports the
#    wheel but skips its pytest.
# 4. Builds the Rust CLI (`cargo build --release --bin pneu`) first: the parity
#    tests run `cargo run --release -q -- --scenario sine-0.25 ...` and
#    compare its JSON with pneu.simulate().
# 5. After the tests, in the newest interpreter's cp310 environment, the static
#    checks (crates/pneu-py/tools/typecheck.sh): mypy --strict on the Python
#    snippets of README.md and crates/pneu-py/README.md and on the bench
#    scripts, python -m mypy.stubtest pneu._pneu (allowlist
#    crates/pneu-py/tools/stubtest-allowlist.txt) and ruff check.
#    PNEU_PY_CHECKS=skip leaves them out.
#
# Needs: python3 (>= 3.9, with the venv module), cargo, network access to
# PyPI and crates.io. Exit status: non-zero if any step or test fails.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
VENV_BASE="${PNEU_PY_VENV:-$ROOT/target/py-venv}"
WHEELS="$TARGET/py-wheel"

say() { printf '\n==== %s ====\n' "$*"; }
die() { printf 'python-test.sh: %s\n' "$*" >&2; exit 1; }
now() { date +%s; }

command -v cargo >/dev/null || die "cargo not found (install Rust with rustup first)"

# "3.X" of an interpreter that runs and is >= 3.9, else nothing.
py_minor() {
  "$1" -c 'import sys; v = sys.version_info; print(f"{v[0]}.{v[1]}") if v >= (3, 9) and sys.implementation.name == "cpython" else None' 2>/dev/null \
    | grep -E '^3\.[0-9]+$' || true
}

# The interpreters to test, one per line as "3.X path", oldest first.
find_pythons() {
  if [ -n "${PYTHON:-}" ]; then
    local v; v="$(py_minor "$PYTHON")"
    [ -n "$v" ] || die "$PYTHON does not run or is older than CPython 3.9"
    echo "$v $PYTHON"
    return
  fi
  local pyenv_root="${PYENV_ROOT:-$HOME/.pyenv}" m p v
  for m in 9 10 11 12 13 14; do
    p=""
    if command -v "python3.$m" >/dev/null 2>&1 && [ -n "$(py_minor "python3.$m")" ]; then
      p="$(command -v "python3.$m")"
    else
      # pyenv shims only run the versions pyenv has activated; the
      # installed versions are usable directly.
      for cand in $(ls -d "$pyenv_root"/versions/3."$m".* 2>/dev/null | sort -V -r); do
        if [ -x "$cand/bin/python3.$m" ] && [ -n "$(py_minor "$cand/bin/python3.$m")" ]; then
          p="$cand/bin/python3.$m"
          break
        fi
      done
    fi
    [ -n "$p" ] && echo "3.$m $p"
  done
}

mapfile -t FOUND < <(find_pythons)
if [ "${#FOUND[@]}" -eq 0 ]; then
  v="$(py_minor python3)"
  [ -n "$v" ] || die "no CPython >= 3.9 found (python3.9 ... python3.14, pyenv, python3); set PYTHON=/path/to/python3"
  FOUND=("$v $(command -v python3)")
  echo "python-test.sh: no python3.9 ... python3.14 found: testing python3 ($v) only"
  FALLBACK=1
fi
OLDEST="${FOUND[0]}"
NEWEST="${FOUND[${#FOUND[@]}-1]}"
if [ "$OLDEST" = "$NEWEST" ]; then
  TEST_PYTHONS=("$NEWEST")
  if [ -z "${PYTHON:-}" ] && [ -z "${FALLBACK:-}" ]; then
    echo "python-test.sh: only CPython ${NEWEST%% *} found: one interpreter tested"
  fi
else
  TEST_PYTHONS=("$OLDEST" "$NEWEST")
fi
printf 'interpreters found:\n'; printf '  %s\n' "${FOUND[@]}"
printf 'tested: %s\n' "$(printf '%s ' "${TEST_PYTHONS[@]%% *}")"

# A fresh virtual environment at $2 for interpreter $1.
make_venv() {
  local python="$1" venv="$2"
  rm -rf "$venv"
  mkdir -p "$(dirname "$venv")"
  if ! "$python" -m venv "$venv" 2>/dev/null; then
    # Debian without python3-venv: fall back to virtualenv from PyPI.
    rm -rf "$venv"
    "$python" -m pip install --user --quiet virtualenv \
      || die "cannot create a virtual environment (install python3-venv, or pip install virtualenv)"
    "$python" -m virtualenv --quiet "$venv"
  fi
  local py="$venv/bin/python"
  [ -x "$py" ] || py="$venv/Scripts/python.exe"   # Windows layout
  "$py" -m pip install --quiet --upgrade pip
  echo "$py"
}

t0=$(now)
say "build environment with maturin (CPython ${NEWEST%% *})"
BPY="$(make_venv "${NEWEST#* }" "$VENV_BASE-build" | tail -1)"
"$BPY" -m pip install --quiet "maturin>=1.9.4,<2"
"$BPY" -m maturin --version

# One wheel per stable-ABI feature, each in its own directory; prints its path.
build_wheel() {
  local feature="$1" tag="$2" out="$WHEELS/$1"
  "$BPY" -m maturin build --manifest-path "$ROOT/crates/pneu-py/Cargo.toml" \
    --interpreter "$BPY" --features "$feature" --out "$out" ${PNEU_MATURIN_FLAGS:-} >&2
  local found
  shopt -s nullglob
  found=("$out"/pneu-*.whl)
  shopt -u nullglob
  [ "${#found[@]}" -eq 1 ] || die "expected one wheel in $out, found ${#found[@]}"
  case "$(basename "${found[0]}")" in
    *-"$tag"-abi3-*) ;;
    *) die "$(basename "${found[0]}") is not a $tag-abi3 wheel" ;;
  esac
  ls -l "${found[0]}" >&2
  echo "${found[0]}"
}

rm -rf "$WHEELS"
# pip's PEP 517 path and `maturin build` share the workspace's target dir.
say "maturin build --features abi3-py39, profile dist (cp39-abi3: CPython >= 3.9)"
WHEEL39="$(build_wheel abi3-py39 cp39)"
WHEEL310=""
newest_minor="${NEWEST%% *}"; newest_minor="${newest_minor#3.}"
if [ "$newest_minor" -ge 10 ]; then
  say "maturin build --features abi3-py310, profile dist (cp310-abi3: CPython >= 3.10, vectorcall)"
  WHEEL310="$(build_wheel abi3-py310 cp310)"
else
  echo "python-test.sh: the newest CPython is ${NEWEST%% *}: no cp310-abi3 wheel"
fi
t1=$(now)

say "the Rust CLI (for the parity tests)"
(cd "$ROOT" && cargo build --release --bin pneu)
t2=$(now)

# Run from a scratch directory: `import pneu` must find the installed
# package, not the source tree.
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
# What is tested: "3.X python wheel venv", one line each.
RUNS=()
for entry in "${TEST_PYTHONS[@]}"; do
  ver="${entry%% *}"
  if [ "$entry" = "$NEWEST" ] && [ -n "$WHEEL310" ]; then
    RUNS+=("$entry $WHEEL39 $VENV_BASE-$ver-cp39")
    RUNS+=("$entry $WHEEL310 $VENV_BASE-$ver")
  else
    RUNS+=("$entry $WHEEL39 $VENV_BASE-$ver")
  fi
done
summary=""
for run in "${RUNS[@]}"; do
  read -r ver python wheel venv <<< "$run"
  entry="$ver $python"
  wname="$(basename "$wheel")"
  ta=$(now)
  say "CPython $ver ($python): fresh environment, $wname, the test tools"
  PY="$(make_venv "$python" "$venv" | tail -1)"
  "$PY" -m pip install --quiet --progress-bar off ${PNEU_PIP_FLAGS:-} "$wheel" \
    pytest matplotlib "dask[distributed]" tqdm pandas xarray control pyarrow scipy
  "$PY" -c 'import numpy, matplotlib, pytest, distributed, tqdm, pandas, xarray, control; print("numpy", numpy.__version__, "matplotlib", matplotlib.__version__, "pytest", pytest.__version__, "distributed", distributed.__version__, "tqdm", tqdm.__version__, "pandas", pandas.__version__, "xarray", xarray.__version__, "control", control.__version__)'
  (cd "$WORK" && "$PY" -c 'import pneu, sys; print("pneu", pneu.__version__, "from", pneu.__file__, "on", sys.version.split()[0]); sys.exit(0 if "site-packages" in pneu.__file__ else 1)') \
    || die "pneu was not imported from the virtual environment"
  tb=$(now)
  if [ "$entry" = "$OLDEST" ] && [ "$entry" != "$NEWEST" ] && [ "${PNEU_PY_OLDEST:-}" = "skip" ]; then
    echo "PNEU_PY_OLDEST=skip: pytest skipped on CPython $ver (the wheel imports)"
  else
    say "pytest on CPython $ver, $wname"
    (cd "$WORK" && MPLBACKEND=Agg "$PY" -m pytest -p no:cacheprovider -q \
      --rootdir "$ROOT/crates/pneu-py" -c "$ROOT/crates/pneu-py/pyproject.toml" \
      "$ROOT/crates/pneu-py/tests" "$@")
  fi
  tc=$(now)
  summary+="CPython $ver ${wname#pneu-*-}: environment $((tb - ta))s, tests $((tc - tb))s; "
  LAST_PY="$PY"
done

if [ "${PNEU_PY_CHECKS:-}" = "skip" ]; then
  echo "PNEU_PY_CHECKS=skip: mypy, stubtest and ruff skipped"
else
  say "static checks on CPython ${NEWEST%% *}: mypy --strict (README snippets, bench), stubtest, ruff"
  td=$(now)
  "$ROOT/crates/pneu-py/tools/typecheck.sh" "$LAST_PY"
  summary+="static checks $(( $(now) - td ))s; "
fi

say "done"
printf 'build env + wheel %ss, CLI build %ss; %s\n' $((t1 - t0)) $((t2 - t1)) "$summary"
