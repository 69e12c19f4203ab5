#!/usr/bin/env bash
# scripts/rtic-example.sh - build (not run) the integration skeletons of
# docs/firmware.md for thumbv7em-none-eabihf: firmware/rtic-example, bins
# `rtic` (RTIC 2, a hardware task bound to SysTick) and `systick` (plain
# cortex-m-rt, `#[exception] fn SysTick`), with clippy -D warnings and
# rustfmt. About a minute from scratch, seconds when up to date.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="$ROOT/firmware/rtic-example"
TARGET=thumbv7em-none-eabihf
if [ ! -d "$(rustc --print target-libdir --target "$TARGET" 2>/dev/null || echo /nonexistent)" ]; then
    rustup target add "$TARGET"
fi
cd "$DIR"
cargo fmt -- --check
cargo clippy --release --locked --quiet --target-dir "$DIR/target" -- -D warnings
cargo build --release --locked --quiet --target-dir "$DIR/target"
size_of() { if command -v llvm-size >/dev/null; then llvm-size "$1" | tail -n 1; else ls -l "$1"; fi; }
echo "== firmware/rtic-example builds for $TARGET:"
size_of "$DIR/target/$TARGET/release/rtic"
size_of "$DIR/target/$TARGET/release/systick"
