#!/usr/bin/env bash
# scripts/c-firmware.sh - the closed loop written in C against the diarc C
# ABI (crates/diarc-ffi), on the Cortex-M4F under QEMU, compared bit for bit
# with the Rust firmware; and the controller's own flash / RAM / stack.
#
#   scripts/c-firmware.sh
#
# 1. Installs what a fresh machine lacks: the Rust target
#    thumbv7em-none-eabihf, gcc-arm-none-eabi and qemu-system-arm (apt-get).
# 2. Builds crates/diarc-ffi as a staticlib for thumbv7em-none-eabihf
#    (release, opt-level 3, fat LTO, one codegen unit) and links two C
#    images with arm-none-eabi-gcc (-mcpu=cortex-m4 -mfpu=fpv4-sp-d16
#    -mfloat-abi=hard, --gc-sections):
#    - firmware/c/main.c: the loop of pneu_sim::engine::run in C (reference,
#      rig sensors, diarc_step, metrics, rig step), 10 000 periods, settle
#      2000 (LoopSetup::FIRMWARE), printing the "metrics f32:" line;
#    - firmware/c/footprint.c: diarc_init_paper + diarc_step in a loop and
#      nothing else: its sections are the controller's flash and RAM, its
#      painted stack the controller's stack.
# 3. Runs both under qemu-system-arm -machine mps2-an386 (semihosting,
#    -icount shift=0 as firmware/.cargo/config.toml).
# 4. Requires the C loop's "metrics f32:" line to equal the Rust firmware's
#    exactly: from $PNEU_RUST_FW_OUT (scripts/firmware.sh's output,
#    target/firmware-check/firmware.out) when that file exists, else it
#    builds and runs the Rust firmware itself.
#
# Environment: PNEU_PERIODS (default 10000), PNEU_FW_TIMEOUT (s, 120),
# PNEU_RUST_FW_OUT.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CDIR="$ROOT/firmware/c"
TARGET=thumbv7em-none-eabihf
PERIODS="${PNEU_PERIODS:-10000}"
TIMEOUT="${PNEU_FW_TIMEOUT:-120}"
OUT="$ROOT/target/c-firmware"
LIBDIR="${CARGO_TARGET_DIR:-$ROOT/target}/ffi-thumb"
mkdir -p "$OUT"

say() { printf '== %s\n' "$*"; }
die() { printf 'c-firmware.sh: %s\n' "$*" >&2; exit 1; }

# ---- 1. prerequisites ----------------------------------------------------------
command -v cargo >/dev/null || die "cargo not found (install Rust with rustup first)"
if [ ! -d "$(rustc --print target-libdir --target "$TARGET" 2>/dev/null || echo /nonexistent)" ]; then
    say "rustup target add $TARGET"
    rustup target add "$TARGET"
fi
need=()
command -v arm-none-eabi-gcc >/dev/null || need+=(gcc-arm-none-eabi)
command -v qemu-system-arm >/dev/null || need+=(qemu-system-arm)
if [ "${#need[@]}" -gt 0 ]; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null || die "${need[*]} missing; run as root or install sudo"
        SUDO="sudo"
    fi
    say "apt-get install -y ${need[*]}"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}"
fi
arm-none-eabi-gcc --version | head -n 1

# ---- 2. build ----------------------------------------------------------------------
say "build crates/diarc-ffi staticlib ($TARGET, release, fat LTO)"
CARGO_PROFILE_RELEASE_OPT_LEVEL=3 CARGO_PROFILE_RELEASE_LTO=fat CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 \
CARGO_PROFILE_RELEASE_PANIC=abort \
    cargo build --quiet --release -p diarc-ffi --target "$TARGET" \
    --manifest-path "$ROOT/Cargo.toml" --target-dir "$LIBDIR"
LIB="$LIBDIR/$TARGET/release/libdiarc_ffi.a"
[ -f "$LIB" ] || die "no $LIB"

CFLAGS=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c11 -O2
        -ffreestanding -ffunction-sections -fdata-sections -fno-common -Wa,--noexecstack
        -Wall -Wextra -Werror -I "$ROOT/crates/diarc-ffi/include" -I "$CDIR")
LDFLAGS=(-nostdlib -T "$CDIR/link.ld" -Wl,--gc-sections)
build_elf() {   # $1: main source, $2: output name, $3...: extra flags
    local src="$1" name="$2"; shift 2
    arm-none-eabi-gcc "${CFLAGS[@]}" "$@" -o "$OUT/$name.elf" "$src" "$CDIR/board.c" \
        "${LDFLAGS[@]}" -Wl,-Map="$OUT/$name.map" "$LIB" -lgcc
}
say "link the C images (arm-none-eabi-gcc)"
build_elf "$CDIR/main.c" c-firmware -DPERIODS="${PERIODS}u"
build_elf "$CDIR/footprint.c" c-footprint
arm-none-eabi-gcc "${CFLAGS[@]}" -c -o "$OUT/board.o" "$CDIR/board.c"

QEMU=(qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic
      -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off -kernel)
run_elf() {   # $1: name
    local rc=0 start end
    start=$(date +%s%N)
    timeout "$TIMEOUT" "${QEMU[@]}" "$OUT/$1.elf" >"$OUT/$1.out" 2>"$OUT/$1.err" || rc=$?
    end=$(date +%s%N)
    cat "$OUT/$1.out"
    cat "$OUT/$1.err" >&2
    echo "QEMU wall time ($1): $(( (end - start) / 1000000 )) ms (exit status $rc)"
    [ "$rc" -eq 0 ] || die "$1 failed (exit status $rc; 124 = timeout after ${TIMEOUT} s)"
}

# ---- 3. run ----------------------------------------------------------------------
say "run the C loop under QEMU ($PERIODS periods)"
run_elf c-firmware
say "run the controller-only image under QEMU"
run_elf c-footprint

# ---- 4. compare with the Rust firmware --------------------------------------------
rust_out="${PNEU_RUST_FW_OUT:-}"
if [ -z "$rust_out" ] || [ ! -f "$rust_out" ]; then
    say "build and run the Rust firmware (firmware/, $PERIODS periods)"
    rust_out="$OUT/rust-firmware.out"
    (cd "$ROOT/firmware" && PNEU_PERIODS="$PERIODS" timeout "$TIMEOUT" cargo run --release --quiet \
        --target-dir "$ROOT/firmware/target") >"$rust_out" \
        || die "the Rust firmware failed"
fi
c_line="$(grep '^metrics f32:' "$OUT/c-firmware.out" || true)"
r_line="$(grep '^metrics f32:' "$rust_out" || true)"
[ -n "$c_line" ] || die "no metrics line from the C firmware"
[ -n "$r_line" ] || die "no metrics line in $rust_out"
if [ "$c_line" != "$r_line" ]; then
    echo "MISMATCH between the C loop and the Rust firmware:" >&2
    echo "  C:    $c_line" >&2
    echo "  Rust: $r_line" >&2
    exit 1
fi
say "the C loop's metrics line equals the Rust firmware's bit for bit"

# ---- 5. the controller's footprint --------------------------------------------------
say "controller-only image (firmware/c/footprint.c + libdiarc_ffi.a, --gc-sections)"
sec() { arm-none-eabi-size -A "$1" | awk -v s="$2" '$1 == s {print $2; f=1} END {if (!f) print 0}'; }
text=$(sec "$OUT/c-footprint.elf" .text); rodata=$(sec "$OUT/c-footprint.elf" .rodata)
vt=$(sec "$OUT/c-footprint.elf" .vector_table)
data=$(sec "$OUT/c-footprint.elf" .data); bss=$(sec "$OUT/c-footprint.elf" .bss)
board_text=$(arm-none-eabi-size -A "$OUT/board.o" | awk '$1 ~ /^\.text/ {s += $2} END {print s + 0}')
echo "  flash: .vector_table $vt + .text $text + .rodata $rodata = $((vt + text + rodata)) bytes (board.c's own .text: $board_text bytes)"
echo "  RAM:   .data $data + .bss $bss (the $(grep -o 'handle [0-9]*' "$OUT/c-footprint.out" | awk '{print $2}')-byte handle in a DIARC_CONTROLLER_SIZE static) bytes, plus the stack below"
grep '^stack peak\|^footprint\|^instructions' "$OUT/c-footprint.out" | sed 's/^/  /'
