#!/usr/bin/env bash
# scripts/pil.sh - processor in the loop: the controller as firmware on the
# Cortex-M4F under QEMU (firmware/c/pil.c on the diarc C ABI), the rig and
# the engine (pneu_sim::run) on the host (crates/diarc-ffi/examples/
# pil_host.rs), in lockstep over QEMU's serial port (CMSDK UART0, TCP).
#
#   scripts/pil.sh
#
# 1. sine-0.25 for PNEU_PIL_PERIODS (default 20000 = 20 s): the metrics line
#    must equal the host-only f32 run (pneu_sim::run_paper_sine) bit for
#    bit; prints the wall time.
# 2. The same loop with a host-side fault injector (seed PNEU_PIL_SEED,
#    default 1; 2 per mille of the frames dropped, 2 per mille with one bit
#    flipped) for PNEU_PIL_INJECT_PERIODS (default 5000): every injected
#    fault must come back as a period in which the firmware applied its
#    safe command (CRC error or timeout), the counts of both sides must
#    agree, and the run must complete.
# Installs what is missing like scripts/c-firmware.sh.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CDIR="$ROOT/firmware/c"
TARGET=thumbv7em-none-eabihf
PERIODS="${PNEU_PIL_PERIODS:-20000}"
INJECT_PERIODS="${PNEU_PIL_INJECT_PERIODS:-5000}"
SEED="${PNEU_PIL_SEED:-1}"
OUT="$ROOT/target/pil"
LIBDIR="${CARGO_TARGET_DIR:-$ROOT/target}/ffi-thumb"
mkdir -p "$OUT"

say() { printf '== %s\n' "$*"; }
die() { printf 'pil.sh: %s\n' "$*" >&2; exit 1; }

if [ ! -d "$(rustc --print target-libdir --target "$TARGET" 2>/dev/null || echo /nonexistent)" ]; then
    rustup target add "$TARGET"
fi
need=()
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
if [ "${#need[@]}" -gt 0 ]; then
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi

say "build the staticlib ($TARGET) and firmware/c/pil.c"
CARGO_PROFILE_RELEASE_OPT_LEVEL=3 CARGO_PROFILE_RELEASE_LTO=fat CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
CARGO_PROFILE_RELEASE_PANIC=abort \
    cargo build --quiet --release -p diarc-ffi --target "$TARGET" \
    --manifest-path "$ROOT/Cargo.toml" --target-dir "$LIBDIR"
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c11 -O2 \
    -ffreestanding -ffunction-sections -fdata-sections -Wa,--noexecstack -Wall -Wextra -Werror \
    -I "$ROOT/crates/diarc-ffi/include" -I "$CDIR" -o "$OUT/pil.elf" "$CDIR/pil.c" "$CDIR/board.c" \
    -nostdlib -T "$CDIR/link.ld" -Wl,--gc-sections "$LIBDIR/$TARGET/release/libdiarc_ffi.a" -lgcc
say "build the host side (release)"
cargo build --quiet --release -p diarc-ffi --example pil_host --manifest-path "$ROOT/Cargo.toml"
HOST="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/pil_host"

free_port() { python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

pil_run() {   # $1: label, $2...: pil_host arguments after the port
    local label="$1"; shift
    local port qpid rc=0 qrc=0
    port="$(free_port)"
    # wait=on: QEMU waits for the host to connect before the firmware runs.
    qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -display none -monitor none \
        -semihosting-config enable=on,target=native \
        -serial "tcp:127.0.0.1:$port,server=on,wait=on,nodelay=on" -kernel "$OUT/pil.elf" \
        >"$OUT/$label.fw.out" 2>"$OUT/$label.fw.err" &
    qpid=$!
    local start end
    start=$(date +%s%N)
    timeout 600 "$HOST" "$port" "$@" >"$OUT/$label.host.out" || rc=$?
    end=$(date +%s%N)
    wait "$qpid" || qrc=$?
    cat "$OUT/$label.host.out" "$OUT/$label.fw.out"
    cat "$OUT/$label.fw.err" >&2
    echo "PIL wall time ($label): $(( (end - start) / 1000000 )) ms"
    [ "$rc" -eq 0 ] || die "$label: host side failed (exit status $rc)"
    [ "$qrc" -eq 0 ] || die "$label: firmware failed (exit status $qrc)"
}

say "PIL: sine-0.25, $PERIODS periods, no injection (must equal the host-only run)"
pil_run clean "$PERIODS"
say "PIL: $INJECT_PERIODS periods with dropped and corrupted frames (seed $SEED)"
pil_run inject "$INJECT_PERIODS" "$SEED" 2 2
say "PIL passed"
