#!/usr/bin/env bash
# Every test of the project, on a fresh machine: installs what is missing
# (Rust components and the Cortex-M target, qemu-system-arm, a Python
# virtual environment with maturin), then runs formatting, lints, the API
# docs (broken intra-doc links fail), the Rust tests, the no_std build,
# `cargo package` of the publishable crates, the release-mode soak, the
# firmware under QEMU and the Python package's tests.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==== %s ====\n' "$*"; }

step "toolchain"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add thumbv7em-none-eabihf
if ! command -v qemu-system-arm >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm
fi

step "rustfmt"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets -- -D warnings
(cd firmware && cargo fmt -- --check && cargo clippy --release -- -D warnings)

step "rustdoc (broken links are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps

step "cargo test (workspace)"
cargo test --workspace

step "no_std build of the core crates for thumbv7em-none-eabihf"
cargo build --release -p pneu-model -p rlse -p diarc -p pneu-sim --target thumbv7em-none-eabihf

step "cargo package (core crates)"
# The publishable crates, packaged together (cargo resolves the path
# dependencies between them through a local overlay of the others)
# and each built from its .crate contents. A clean checkout (CI) needs
# no flag; a working tree with uncommitted changes packages them as they are.
package_flags=()
if [ -n "$(git status --porcelain 2>/dev/null)" ]; then
  echo "(uncommitted changes in the working tree: --allow-dirty)"
  package_flags+=(--allow-dirty)
fi
# Cargo extracts the overlay's .crate files once per path and version and
# then reuses the extraction: on a machine that packaged these versions
# before, a stale copy would be verified instead of this tree. Remove our
# crates' extractions from the local overlays (registry/src/-<hash>).
# Likewise cargo treats registry sources as immutable and reuses their
# compiled artifacts by version: clean those of our crates first.
rm -rf "${CARGO_HOME:-$HOME/.cargo}"/registry/src/-*/{pneu-fpu,pneu-model,rlse,diarc}-[0-9]*
cargo clean -p pneu-fpu -p pneu-model -p rlse -p diarc
cargo package -p pneu-fpu -p pneu-model -p rlse -p diarc ${package_flags[@]+"${package_flags[@]}"}

if [ -f tests/soak.rs ]; then
  step "soak: one simulated hour, release build"
  cargo test --release --test soak
fi

step "commissioning: identify, family, robust tune (release build)"
cargo test --release --test commission --test robust --test reversal

step "estimator updates spread over the axes: closed-loop judgement (release build)"
cargo test --release --test stride

if [ -x scripts/ffi-header.sh ]; then
  step "C header of crates/diarc-ffi (cbindgen, must match the committed one)"
  bash scripts/ffi-header.sh
fi

if [ -x scripts/firmware.sh ]; then
  step "firmware under QEMU"
  bash scripts/firmware.sh
fi

if [ -x scripts/c-firmware.sh ]; then
  step "C example firmware on the diarc C ABI under QEMU (= the Rust firmware's metrics line)"
  PNEU_RUST_FW_OUT=target/firmware-check/firmware.out bash scripts/c-firmware.sh
fi

if [ -x scripts/pil.sh ]; then
  step "processor in the loop: controller under QEMU, rig on the host, lockstep over the UART"
  bash scripts/pil.sh
fi

if [ -x scripts/rtic-example.sh ]; then
  step "integration skeletons (RTIC 2 and cortex-m-rt SysTick) build for thumbv7em-none-eabihf"
  bash scripts/rtic-example.sh
fi

if [ -x scripts/python-test.sh ]; then
  step "python package"
  bash scripts/python-test.sh
fi

step "all tests passed"
