#!/usr/bin/env bash
# scripts/firmware.sh - the pneu closed loop on a Cortex-M4 (QEMU), compared
# bit for bit with the host.
#
#   scripts/firmware.sh
#
# 1. Installs what a fresh machine lacks: the Rust target
#    thumbv7em-none-eabihf (rustup) and qemu-system-arm (apt-get; needs root
#    or sudo).
# 2. Builds firmware/ in release (opt-level 3, fat LTO) and runs it under
#    qemu-system-arm -machine mps2-an386 -icount shift=0 (the runner in
#    firmware/.cargo/config.toml). The firmware runs DIARC (paper gains, f32)
#    against the simulated rig for 10 s of the 0.25 Hz sine via
#    pneu_sim::run_paper_sine, then the extended controller (diarc::extended)
#    in the same loop via pneu_sim::run_extended_sine, prints the metrics,
#    the instruction counts (SysTick, 40 instructions per tick), the
#    footprint, and exits 0/1.
# 3. Runs the host example crates/pneu-sim/examples/host_f32.rs: the same
#    function in f32 on the host, printing the same metrics line.
# 4. Compares the `metrics f32:` and the `metrics f32 extended:` lines of
#    the two sides EXACTLY (every value and its IEEE
#    bit pattern). Tolerance: zero. Both sides run the same code with the same
#    libm (nalgebra `libm-force`, one locked libm version), Rust never fuses
#    a*b+c into an FMA (the firmware's vmla/vmls are the non-fused, twice-
#    rounded VFP forms), f32 is IEEE single on both (SSE on x86-64, FPv4-SP
#    on the M4, no x87 excess precision), f64 is IEEE double on both (soft
#    float on the M4 is correctly rounded), and libm's sqrtf is sqrtss on
#    x86-64 but software on the M4, both correctly rounded. Any difference is
#    therefore a bug (or a different libm version), not rounding noise.
# 5. Checks the instruction budget of both controllers: average
#    instructions per controller period <= PNEU_FW_BUDGET (default 10000). Instruction counts
#    under -icount are deterministic for a given binary.
#
# Environment: PNEU_PERIODS_10KHZ (periods of the 10 kHz run, default 30000
# = 3 s; its metrics ignore the first 10000), PNEU_PERIODS (controller
# periods, default 10000 = 10 s; the
# metrics ignore the first 2000), PNEU_FW_BUDGET, PNEU_FW_TIMEOUT (s, 120).
# Exit status: 0 on success, 1 on firmware failure, mismatch or budget.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
FW="$ROOT/firmware"
TARGET=thumbv7em-none-eabihf
BUDGET="${PNEU_FW_BUDGET:-10000}"
TIMEOUT="${PNEU_FW_TIMEOUT:-120}"
OUT="$ROOT/target/firmware-check"
mkdir -p "$OUT"

say() { printf '== %s\n' "$*"; }
die() { printf 'firmware.sh: %s\n' "$*" >&2; exit 1; }

# ---- 1. prerequisites --------------------------------------------------------
command -v cargo >/dev/null || die "cargo not found (install Rust with rustup first)"
if ! rustc --print target-libdir --target "$TARGET" >/dev/null 2>&1 \
   || [ ! -d "$(rustc --print target-libdir --target "$TARGET")" ]; then
    command -v rustup >/dev/null || die "target $TARGET missing and rustup not found"
    say "rustup target add $TARGET"
    rustup target add "$TARGET"
fi
if ! command -v qemu-system-arm >/dev/null; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        command -v sudo >/dev/null || die "qemu-system-arm missing; run as root or install sudo"
        SUDO="sudo"
    fi
    say "apt-get install -y qemu-system-arm"
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y qemu-system-arm
fi
qemu-system-arm --version | head -n 1

# The host and the firmware must use the same libm (and nalgebra/simba)
# versions, or bit-for-bit equality is not to be expected.
host_lock="$ROOT/Cargo.lock"
if ! grep -q 'name = "pneu-sim"' "$host_lock" 2>/dev/null && [ -f "$ROOT/crates/pneu-sim/Cargo.lock" ]; then
    host_lock="$ROOT/crates/pneu-sim/Cargo.lock"   # pneu-sim not yet a workspace member
fi
lock_version() { awk -v n="$1" '$0 == "name = \"" n "\"" {getline; gsub(/version = |"/, ""); print; exit}' "$2"; }
for crate in libm nalgebra simba; do
    h="$(lock_version "$crate" "$host_lock")"
    f="$(lock_version "$crate" "$FW/Cargo.lock")"
    [ "$h" = "$f" ] || die "$crate differs: host $h ($host_lock) vs firmware $f (firmware/Cargo.lock); align the locks"
done

# ---- 2. firmware ---------------------------------------------------------------
say "build firmware (release, $TARGET)"
(cd "$FW" && cargo build --release --quiet --target-dir "$FW/target")
ELF="$FW/target/$TARGET/release/pneu-firmware"
if command -v llvm-size >/dev/null; then
    llvm-size -A "$ELF" | awk '$1 ~ /^\.(vector_table|text|rodata|data|bss|uninit)$/ {printf "  %-14s %8d bytes\n", $1, $2}'
fi

say "run firmware under QEMU"
start=$(date +%s%N)
set +e
(cd "$FW" && timeout "$TIMEOUT" cargo run --release --quiet) >"$OUT/firmware.out" 2>"$OUT/firmware.err"
fw_rc=$?
set -e
end=$(date +%s%N)
wall_ms=$(( (end - start) / 1000000 ))
cat "$OUT/firmware.out"
grep -v '^ *Running\|^ *Finished\|^ *Compiling' "$OUT/firmware.err" >&2 || true
echo "QEMU wall time: ${wall_ms} ms (exit status $fw_rc)"
[ "$fw_rc" -eq 0 ] || die "firmware failed (exit status $fw_rc; 124 = timeout after ${TIMEOUT} s)"

# ---- 3. host ------------------------------------------------------------------
say "run host example (f32)"
cargo run --release --quiet --manifest-path "$ROOT/crates/pneu-sim/Cargo.toml" \
    --target-dir "$ROOT/target" --example host_f32 >"$OUT/host.out"
cat "$OUT/host.out"

# ---- 4. compare -----------------------------------------------------------------
compare_lines() {   # $1: the line prefix (a grep pattern), $2: label
    local fw_line host_line
    fw_line="$(grep "^$1" "$OUT/firmware.out" || true)"
    host_line="$(grep "^$1" "$OUT/host.out" || true)"
    [ -n "$fw_line" ] || die "no $2 metrics line from the firmware"
    [ -n "$host_line" ] || die "no $2 metrics line from the host"
    if [ "$fw_line" != "$host_line" ]; then
        echo "MISMATCH between firmware and host ($2):" >&2
        echo "  firmware: $fw_line" >&2
        echo "  host:     $host_line" >&2
        # Per field: the difference in units in the last place, for diagnosis.
        paste -d' ' <(tr ' ' '\n' <<<"$fw_line") <(tr ' ' '\n' <<<"$host_line") | while read -r a b; do
            [ "$a" = "$b" ] && continue
            if [[ "$a" == */* && "$b" == */* ]]; then
                ua=$((16#${a##*/})); ub=$((16#${b##*/}))
                echo "  ${a%%=*}: ${a#*=} vs ${b#*=} ($((ua - ub)) ulp)" >&2
            else
                echo "  $a vs $b" >&2
            fi
        done
        exit 1
    fi
}
compare_lines 'metrics f32:' "DIARC"
compare_lines 'metrics f32 extended:' "extended controller"
compare_lines 'metrics f32 stride2:' "DIARC with estimation_stride 2"
compare_lines 'metrics f32 10khz:' "DIARC at 10 kHz"
say "firmware and host metrics agree bit for bit (DIARC, the extended controller, DIARC with estimation_stride 2, DIARC at 10 kHz)"

# ---- 5. instruction counts --------------------------------------------------------
grep '^instructions\|^calibration\|^footprint\|^stack' "$OUT/firmware.out"
ctrl_avg="$(sed -n 's/^instructions controller: avg=\([0-9]*\)\..*/\1/p' "$OUT/firmware.out")"
[ -n "$ctrl_avg" ] || die "no controller instruction count"
if [ "$ctrl_avg" -gt "$BUDGET" ]; then
    die "controller: $ctrl_avg instructions per period on average, budget $BUDGET"
fi
say "controller: $ctrl_avg instructions per period on average (budget $BUDGET)"
ext_avg="$(sed -n 's/^instructions extended controller: avg=\([0-9]*\)\..*/\1/p' "$OUT/firmware.out")"
[ -n "$ext_avg" ] || die "no extended controller instruction count"
if [ "$ext_avg" -gt "$BUDGET" ]; then
    die "extended controller: $ext_avg instructions per period on average, budget $BUDGET"
fi
say "extended controller: $ext_avg instructions per period on average (budget $BUDGET)"
s2_line="$(grep '^instructions controller stride2:' "$OUT/firmware.out" || true)"
[ -n "$s2_line" ] || die "no stride-2 controller instruction count"
say "DIARC with estimation_stride 2: ${s2_line#instructions controller stride2: }"
ctrl10="$(sed -n 's/^instructions controller 10khz: avg=\([0-9]*\)\..*/\1/p' "$OUT/firmware.out")"
[ -n "$ctrl10" ] || die "no 10 kHz controller instruction count"
# 0.1 ms at 168 MHz = 16,800 cycles. Instructions are not cycles: with the
# call mix of firmware/tools/mix.py (about 70 vdiv.f32 at 14 cycles, loads
# and taken branches at 2) a period costs 1.3-1.7 cycles per instruction.
if [ "$ctrl10" -gt 16800 ]; then
    die "10 kHz: controller $ctrl10 instructions per period, more than the 16800 cycles of a 168 MHz 0.1 ms period"
fi
say "10 kHz: controller $ctrl10 instructions per period = $((ctrl10 * 100 / 16800)) % of the 16800 cycles of a 0.1 ms period at 168 MHz (at 1.3-1.7 cycles per instruction: $((ctrl10 * 130 / 16800))-$((ctrl10 * 170 / 16800)) % of the period)"
