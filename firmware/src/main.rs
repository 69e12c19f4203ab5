//! # pneu firmware: the closed loop on a Cortex-M4 (QEMU `mps2-an386`)
//!
//! Runs [`pneu_sim::run_paper_sine`] (and then
//! [`pneu_sim::run_extended_sine`], the extended controller, and
//! [`pneu_sim::run_paper_sine_with`] with the estimator updates spread over
//! the axes, `estimation_stride` 2, in the same loop; then the 10 kHz loop)
//! in f32 (DIARC with the paper's gains
//! against the on-chip simulated rig `Rig::<f32, 2>::paper_like()`, 0.25 Hz
//! sine, [`LoopSetup::FIRMWARE`]), prints the metrics line in the same format
//! as the host example `crates/pneu-sim/examples/host_f32.rs`, and counts the
//! instructions of each part of a period with SysTick:
//!
//! * SysTick runs from the core clock with the maximum reload (2^24 - 1).
//!   Under `qemu-system-arm -icount shift=0` every instruction advances the
//!   virtual clock by 1 ns and the mps2 SysTick runs at 25 MHz, so one tick
//!   is exactly 40 instructions.
//! * The probe reads SysTick's current value just before and just after a
//!   section; the difference (modulo 2^24) is the section's ticks. Sums, max
//!   and count are kept per section; averages over the 10 000 periods have a
//!   resolution far below one tick, a single period's max is +- 1 tick
//!   (40 instructions).
//! * An empty section measures the probe's own overhead.
//!
//! It also prints the footprint (`size_of` of the controller and the rig)
//! and the peak stack use (the stack is painted at start and scanned at the
//! end), then exits through semihosting: 0 if the run completed with finite
//! metrics and rms errors below 5 mm, 1 otherwise (also on panic or fault).
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio};
use pneu_sim::{
    run_extended_sine, run_paper_sine, run_paper_sine_with, write_footprint, write_metrics,
    write_metrics_tagged, LoopSetup, Probe, Section,
};

/// One tick of the 25 MHz SysTick at 1 ns per instruction.
const INSTRUCTIONS_PER_TICK: u64 = 40;
/// SysTick's counter is 24 bits wide.
const SYST_MASK: u32 = 0x00FF_FFFF;
/// Controller periods to run: `PNEU_PERIODS` at build time, else
/// [`LoopSetup::FIRMWARE`]'s 10 000 (10 s).
const PERIODS: u32 = match option_env!("PNEU_PERIODS") {
    Some(s) => parse_u32(s),
    None => LoopSetup::FIRMWARE.periods,
};

/// Periods of the 10 kHz run: `PNEU_PERIODS_10KHZ` at build time, else
/// [`LoopSetup::FIRMWARE_10KHZ`]'s 30 000 (3 s).
const PERIODS_10KHZ: u32 = match option_env!("PNEU_PERIODS_10KHZ") {
    Some(s) => parse_u32(s),
    None => LoopSetup::FIRMWARE_10KHZ.periods,
};

/// Cycles of one 0.1 ms period of a 168 MHz Cortex-M4F.
const CYCLES_10KHZ: u64 = 16_800;

const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    assert!(!b.is_empty(), "PNEU_PERIODS must be a decimal number");
    let mut v = 0u32;
    let mut i = 0;
    while i < b.len() {
        assert!(
            b[i].is_ascii_digit(),
            "PNEU_PERIODS must be a decimal number"
        );
        v = v * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    v
}

/// Word written over the free stack at start.
const PAINT: u32 = 0xA5A5_A5A5;

/// A line buffer: each line goes to the host in one semihosting call.
struct Line {
    buf: [u8; 768],
    len: usize,
}

impl Line {
    const fn new() -> Self {
        Self {
            buf: [0; 768],
            len: 0,
        }
    }

    fn flush(&mut self) {
        if let Ok(mut out) = hio::hstdout() {
            let _ = out.write_all(&self.buf[..self.len]);
        }
        self.len = 0;
    }
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let b = s.as_bytes();
        let end = self.len + b.len();
        if end > self.buf.len() {
            return Err(core::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(b);
        self.len = end;
        Ok(())
    }
}

/// Ticks of one section: sum, max, count.
#[derive(Copy, Clone)]
struct Stat {
    sum: u64,
    max: u32,
    count: u32,
}

impl Stat {
    const ZERO: Self = Self {
        sum: 0,
        max: 0,
        count: 0,
    };

    fn add(&mut self, ticks: u32) {
        self.sum += ticks as u64;
        self.count += 1;
        if ticks > self.max {
            self.max = ticks;
        }
    }

    /// Average instructions, in tenths (one decimal).
    fn avg_tenths(&self) -> u64 {
        (self.sum * INSTRUCTIONS_PER_TICK * 10 + self.count as u64 / 2) / (self.count.max(1) as u64)
    }
}

/// The SysTick probe.
struct SysTickProbe {
    start: u32,
    stats: [Stat; 5],
}

const OVERHEAD: usize = 4;

fn slot(s: Section) -> usize {
    match s {
        Section::Reference => 0,
        Section::Sensors => 1,
        Section::Controller => 2,
        Section::Rig => 3,
    }
}

impl SysTickProbe {
    const fn new() -> Self {
        Self {
            start: 0,
            stats: [Stat::ZERO; 5],
        }
    }

    #[inline(always)]
    fn now() -> u32 {
        SYST::get_current()
    }

    #[inline(always)]
    fn record(&mut self, i: usize) {
        let now = Self::now();
        // A down-counter: elapsed = start - now (mod 2^24).
        let ticks = self.start.wrapping_sub(now) & SYST_MASK;
        self.stats[i].add(ticks);
    }
}

impl Probe for SysTickProbe {
    #[inline(always)]
    fn enter(&mut self, s: Section) {
        #[cfg(feature = "markers")]
        markers::enter(slot(s));
        #[cfg(not(feature = "markers"))]
        let _ = s;
        self.start = Self::now();
    }

    #[inline(always)]
    fn leave(&mut self, s: Section) {
        self.record(slot(s));
        #[cfg(feature = "markers")]
        markers::leave(slot(s));
    }
}

/// Feature `markers` (profiling builds only, see `tools/mix.py`): one
/// never-inlined function per section boundary, so a QEMU execution trace
/// (`-d in_asm,exec,nochain`) shows exactly where each section starts and
/// ends. Off by default: the timed build has no markers.
#[cfg(feature = "markers")]
mod markers {
    // Each marker's body differs (so no two get merged) and is an `asm!`
    // block with side effects (so no call gets removed).
    macro_rules! marker {
        ($name:ident, $v:expr) => {
            #[inline(never)]
            #[no_mangle]
            pub extern "C" fn $name() {
                // SAFETY: writes r0 only, which is declared clobbered.
                unsafe { core::arch::asm!("movs r0, #{v}", v = const $v, out("r0") _) };
            }
        };
    }
    marker!(pneu_marker_enter_reference, 1);
    marker!(pneu_marker_enter_sensors, 2);
    marker!(pneu_marker_enter_controller, 3);
    marker!(pneu_marker_enter_rig, 4);
    marker!(pneu_marker_leave_reference, 11);
    marker!(pneu_marker_leave_sensors, 12);
    marker!(pneu_marker_leave_controller, 13);
    marker!(pneu_marker_leave_rig, 14);

    #[inline(always)]
    pub fn enter(slot: usize) {
        match slot {
            0 => pneu_marker_enter_reference(),
            1 => pneu_marker_enter_sensors(),
            2 => pneu_marker_enter_controller(),
            _ => pneu_marker_enter_rig(),
        }
    }

    #[inline(always)]
    pub fn leave(slot: usize) {
        match slot {
            0 => pneu_marker_leave_reference(),
            1 => pneu_marker_leave_sensors(),
            2 => pneu_marker_leave_controller(),
            _ => pneu_marker_leave_rig(),
        }
    }
}

extern "C" {
    /// End of .bss/.uninit (cortex-m-rt): the lowest address the stack may reach.
    static mut __sheap: u32;
    /// Initial stack pointer (cortex-m-rt): the top of RAM.
    static _stack_start: u32;
}

/// Fill the free stack below the current stack pointer (minus a margin for
/// this function's own frame) with [`PAINT`].
#[inline(never)]
fn paint_stack() {
    let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = (bottom + 3) & !3;
    while p + 256 < sp {
        // SAFETY: [bottom, sp - 256) is RAM that nothing uses yet: above
        // .bss, below the live stack.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Peak stack use so far, bytes: from the top of RAM down to the lowest
/// word that is no longer [`PAINT`].
fn stack_peak() -> usize {
    let bottom = (core::ptr::addr_of_mut!(__sheap) as usize + 3) & !3;
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = bottom;
    // SAFETY: reads of RAM between .bss and the stack top.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

#[entry]
fn main() -> ! {
    paint_stack();
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        fail("peripherals taken twice")
    };
    cp.SYST.disable_interrupt();
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(SYST_MASK);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();

    let mut probe = SysTickProbe::new();
    // Calibration: 4000 one-instruction NOPs must take 100 ticks (+ the
    // probe's couple of instructions) if QEMU really runs with
    // `-icount shift=0` and SysTick at 25 MHz.
    let t0 = SysTickProbe::now();
    // SAFETY: NOPs only.
    unsafe {
        core::arch::asm!(
            ".rept 4000",
            "nop",
            ".endr",
            options(nomem, nostack, preserves_flags)
        )
    };
    let t1 = SysTickProbe::now();
    let calibration = t0.wrapping_sub(t1) & SYST_MASK;

    // The probe's own cost: an empty section, many times.
    for _ in 0..1000 {
        probe.start = SysTickProbe::now();
        probe.record(OVERHEAD);
    }

    let setup = LoopSetup::FIRMWARE.with_periods(PERIODS);
    let mut line = Line::new();
    let metrics = match run_paper_sine::<f32, _>(&setup, &mut probe) {
        Ok(m) => m,
        Err(e) => {
            let _ = writeln!(line, "configuration error: {e}");
            line.flush();
            fail("configuration error")
        }
    };

    let _ = writeln!(
        line,
        "calibration: 4000 nop = {calibration} ticks (expected 100 with -icount shift=0: 40 instructions per tick)"
    );
    line.flush();
    let _ = write_metrics(&mut line, &setup, &metrics);
    let _ = line.write_str("\n");
    line.flush();
    let _ = write_footprint(&mut line);
    let _ = writeln!(line, " (thumbv7em)");
    line.flush();
    let _ = writeln!(
        line,
        "run: {} periods of {} s, settling window {} s, metrics over t in [{} s, {} s)",
        metrics.periods,
        pneu_sim::TS,
        setup.settle_s(),
        setup.settle_s(),
        setup.duration_s()
    );
    line.flush();
    let names = [
        "reference",
        "sensors",
        "controller",
        "rig",
        "probe-overhead",
    ];
    for (name, st) in names.iter().zip(probe.stats.iter()) {
        write_count(&mut line, name, st);
        let _ = line.write_str("\n");
        line.flush();
    }
    let plant = probe.stats[1].sum + probe.stats[3].sum;
    let n = probe.stats[3].count.max(1) as u64;
    let _ = writeln!(
        line,
        "instructions rig period (sensors + rig): avg={} per period",
        (plant * INSTRUCTIONS_PER_TICK + n / 2) / n
    );
    line.flush();
    // The extended controller (diarc::extended) in the same loop.
    let mut ext_probe = SysTickProbe::new();
    let ext = loaded(
        run_extended_sine::<f32, _>(&setup, &mut ext_probe),
        &mut line,
        "extended",
    );
    report_run(
        &mut line,
        (" extended", "extended controller", None),
        &setup,
        &ext,
        &ext_probe,
    );
    // DIARC with its estimator updates spread over the two axes
    // (`estimation_stride` 2: one axis's RLS per period) in the same loop.
    let mut s2_probe = SysTickProbe::new();
    let s2_opts = diarc::LawOptions {
        estimation_stride: 2,
        ..diarc::LawOptions::paper()
    };
    let s2 = loaded(
        run_paper_sine_with::<f32, _>(&setup, s2_opts, &mut s2_probe),
        &mut line,
        "stride 2",
    );
    report_run(
        &mut line,
        (" stride2", "controller stride2", None),
        &setup,
        &s2,
        &s2_probe,
    );
    // The 10 kHz loop: DIARC with the paper's gains at Ts = 0.1 ms against
    // the rig at 0.1 ms.
    let setup10 = LoopSetup::FIRMWARE_10KHZ.with_periods(PERIODS_10KHZ);
    let mut probe10 = SysTickProbe::new();
    let m10 = loaded(
        run_paper_sine::<f32, _>(&setup10, &mut probe10),
        &mut line,
        "10 kHz",
    );
    report_run(
        &mut line,
        (" 10khz", "controller 10khz", Some(CYCLES_10KHZ)),
        &setup10,
        &m10,
        &probe10,
    );
    let _ = writeln!(line, "stack peak: {} bytes", stack_peak());
    line.flush();
    libm_costs(&mut line);

    let sane = |m: &pneu_sim::LoopMetrics<f32>| {
        m.is_finite() && m.samples > 0 && m.rms_e1 < 5e-3 && m.rms_e2 < 5e-3 && m.rms_sigma < 5e-3
    };
    let ok = (100..=101).contains(&calibration)
        && sane(&metrics)
        && sane(&ext)
        && sane(&s2)
        && sane(&m10);
    if ok {
        debug::exit(debug::EXIT_SUCCESS);
    } else {
        fail("metrics out of bounds")
    }
    loop {
        cortex_m::asm::bkpt();
    }
}

/// `instructions {name}: avg=... max=... per period (n=..., 1 tick = 40
/// instructions)`, without the line's end (scripts/firmware.sh reads it).
fn write_count(line: &mut Line, name: &str, st: &Stat) {
    let avg = st.avg_tenths();
    let _ = write!(
        line,
        "instructions {name}: avg={}.{} max={} per period (n={}, 1 tick = {} instructions)",
        avg / 10,
        avg % 10,
        st.max as u64 * INSTRUCTIONS_PER_TICK,
        st.count,
        INSTRUCTIONS_PER_TICK
    );
}

/// The metrics of a run, or the configuration error printed (naming
/// `what`) and the firmware stopped.
fn loaded<M>(run: Result<M, diarc::Error>, line: &mut Line, what: &str) -> M {
    match run {
        Ok(m) => m,
        Err(e) => {
            let _ = writeln!(line, "configuration error ({what}): {e}");
            line.flush();
            fail("configuration error")
        }
    }
}

/// A run's metrics line (`metrics f32{tag}: ...`, compared with the
/// host's by scripts/firmware.sh) and its controller's instruction count
/// (`instructions {name}: avg=... max=... per period (...)`, followed by
/// the cycles of its period if given).
fn report_run(
    line: &mut Line,
    (tag, name, cycles): (&str, &str, Option<u64>),
    setup: &LoopSetup,
    m: &pneu_sim::LoopMetrics<f32>,
    probe: &SysTickProbe,
) {
    let _ = write_metrics_tagged(line, tag, setup, m);
    let _ = line.write_str("\n");
    line.flush();
    write_count(line, name, &probe.stats[slot(Section::Controller)]);
    if let Some(c) = cycles {
        let _ = write!(line, "; {c} cycles per 0.1 ms period at 168 MHz");
    }
    let _ = line.write_str("\n");
    line.flush();
}

/// Average instructions (in tenths) of one call of `f` over 256 inputs
/// spread over `[lo, hi)`, minus the cost of the same loop around the
/// identity.
#[inline(never)]
fn cost<F: Fn(f32) -> f32>(f: F, lo: f32, hi: f32) -> u64 {
    const CALLS: u32 = 256;
    let step = (hi - lo) / CALLS as f32;
    let run = |g: &dyn Fn(f32) -> f32| {
        let mut x = lo;
        let t0 = SysTickProbe::now();
        for _ in 0..CALLS {
            black_box(g(black_box(x)));
            x += step;
        }
        let t1 = SysTickProbe::now();
        (t0.wrapping_sub(t1) & SYST_MASK) as u64
    };
    let base = run(&|x| x);
    let full = run(&f);
    let per = |t: u64| (t * INSTRUCTIONS_PER_TICK * 10 + CALLS as u64 / 2) / CALLS as u64;
    per(full.saturating_sub(base))
}

/// Print what one call of each math function the loop uses costs on this
/// core, through the same path as the controller (nalgebra/simba with
/// `libm-force`, i.e. the `libm` crate's software implementations).
fn libm_costs(line: &mut Line) {
    use nalgebra::ComplexField;
    let rows: [(&str, u64); 7] = [
        (
            "sqrtf (libm, software)",
            cost(ComplexField::sqrt, 0.01, 400.0),
        ),
        (
            "powf (polytropic T)",
            cost(|x| ComplexField::powf(x, 0.35 / 1.35), 0.15, 1.3),
        ),
        ("atanf (S_f)", cost(ComplexField::atan, -300.0, 300.0)),
        ("expf (Stribeck)", cost(ComplexField::exp, -10.0, 0.0)),
        (
            "sin_cos f32 (reference)",
            cost(
                |x| {
                    let (s, c) = ComplexField::sin_cos(x);
                    s + c
                },
                0.0,
                31.4,
            ),
        ),
        ("f32 division", cost(|x| black_box(1.2345f32) / x, 0.5, 4.0)),
        (
            "f64 from u32 * 1e-3 -> f32 (time)",
            cost(|x| x + (black_box(1234u32) as f64 * 1e-3) as f32, 0.0, 1.0),
        ),
    ];
    for (name, tenths) in rows {
        let _ = writeln!(
            line,
            "cost per call: {name}: {}.{} instructions",
            tenths / 10,
            tenths % 10
        );
        line.flush();
    }
    let mut noise = pneu_model::noise::Noise::new(1);
    let t0 = SysTickProbe::now();
    for _ in 0..256 {
        black_box(noise.gaussian());
    }
    let t1 = SysTickProbe::now();
    let tenths =
        ((t0.wrapping_sub(t1) & SYST_MASK) as u64 * INSTRUCTIONS_PER_TICK * 10 + 128) / 256;
    let _ = writeln!(
        line,
        "cost per call: gaussian (f64 soft-float Box-Muller, half the calls use the spare): {}.{} instructions",
        tenths / 10,
        tenths % 10
    );
    line.flush();
}

/// Report `why` on stderr and exit with status 1.
fn fail(why: &str) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = writeln!(err, "firmware FAILED: {why}");
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

#[exception]
unsafe fn HardFault(ef: &ExceptionFrame) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = writeln!(err, "firmware HardFault at pc={:#010x}", ef.pc());
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    if let Ok(mut err) = hio::hstderr() {
        let _ = writeln!(err, "firmware panic: {info}");
    }
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::bkpt();
    }
}
