//! The simulated plant and the metrics for C example firmware (not needed
//! by a real firmware).
//!
//! With these a C program writes the integrator's loop of
//! `pneu_sim::engine::run` itself and prints the same metrics line as
//! `pneu_sim::run_paper_sine` (the Rust firmware):
//!
//! ```c
//! for (uint32_t k = 0; k < periods; k++) {
//!     DiarcReference r; DiarcMeasurement m; float u[2];
//!     pneu_reference_sine025((double)k * 1e-3, &r);
//!     pneu_rig_measure(rig, &m);
//!     diarc_step(ctl, &m, &r, u);
//!     if (pneu_metrics_push(met, k, &r, rig, u) != DIARC_STATUS_OK) break;
//!     pneu_rig_step(rig, u);
//! }
//! pneu_metrics_finish(met, rig);
//! pneu_metrics_write(met, buf, sizeof buf, &n);
//! ```

use crate::{aligned, check_storage, read_in, DiarcMeasurement, DiarcReference, DiarcStatus};
use core::ffi::{c_char, c_void};
use core::fmt::Write;
use core::mem::{align_of, size_of};
use core::ptr;
use diarc::trajectory::Sine;
use diarc::Trajectory;
use nalgebra::SVector;
use pneu_model::{convert as c, Rig};
use pneu_sim::metrics::{MetricsCore, MetricsSetup, Summary};
use pneu_sim::{write_metrics, LoopMetrics, LoopSetup, TS};

/// Bytes of storage a rig handle needs (upper bound on every target).
pub const PNEU_RIG_SIZE: usize = 1536;
/// Alignment, bytes, of a rig handle's storage.
pub const PNEU_RIG_ALIGN: usize = 8;
/// Bytes of storage a metrics handle needs (upper bound on every target).
pub const PNEU_METRICS_SIZE: usize = 1024;
/// Alignment, bytes, of a metrics handle's storage.
pub const PNEU_METRICS_ALIGN: usize = 8;

const RIG_MAGIC: u32 = 0x5249_4721;
const METRICS_MAGIC: u32 = 0x4d45_5452;

const _: () = assert!(size_of::<PneuRig>() <= PNEU_RIG_SIZE);
const _: () = assert!(align_of::<PneuRig>() <= PNEU_RIG_ALIGN);
const _: () = assert!(size_of::<PneuMetrics>() <= PNEU_METRICS_SIZE);
const _: () = assert!(align_of::<PneuMetrics>() <= PNEU_METRICS_ALIGN);

/// The simulated rig `Rig::<f32, 2>::paper_like().with_seed(seed)` (opaque
/// to C).
pub struct PneuRig {
    magic: u32,
    seed: u64,
    rig: Rig<f32, 2>,
}

impl PneuRig {
    /// The rig inside.
    pub fn rig(&self) -> &Rig<f32, 2> {
        &self.rig
    }
}

/// The metrics accumulator (`pneu_sim::metrics::MetricsCore<f32, 2>`, the
/// one behind `pneu_sim::run_paper_sine`; opaque to C).
pub struct PneuMetrics {
    magic: u32,
    seed: u64,
    settle_periods: u32,
    completed: bool,
    summary: Option<LoopMetrics<f32>>,
    core: MetricsCore<'static, f32, 2>,
}

/// # Safety
/// `p`, when not null and aligned to `align`, must point to storage given
/// to the matching init function, not used concurrently.
unsafe fn check_handle<'a, T>(
    p: *mut T,
    align: usize,
    magic_of: impl Fn(*const T) -> *const u32,
    magic: u32,
) -> Result<&'a mut T, DiarcStatus> {
    if p.is_null() {
        return Err(DiarcStatus::NullPointer);
    }
    if !aligned(p, align) {
        return Err(DiarcStatus::Misaligned);
    }
    // SAFETY: non-null, aligned and readable by the contract; only the u32
    // magic word is read (any bit pattern is a valid u32).
    if unsafe { magic_of(p).read_volatile() } != magic {
        return Err(DiarcStatus::NotInitialized);
    }
    // SAFETY: the magic says an init function wrote a whole `T` here;
    // exclusive use is the caller's contract.
    Ok(unsafe { &mut *p })
}

/// # Safety
/// As [`check_handle`].
unsafe fn rig_mut<'a>(p: *mut PneuRig) -> Result<&'a mut PneuRig, DiarcStatus> {
    // SAFETY: forwarded contract; `addr_of!` of a field of a (checked
    // non-null, aligned) pointer creates no reference.
    unsafe { check_handle(p, PNEU_RIG_ALIGN, |q| ptr::addr_of!((*q).magic), RIG_MAGIC) }
}

/// # Safety
/// As [`check_handle`].
unsafe fn metrics_mut<'a>(p: *mut PneuMetrics) -> Result<&'a mut PneuMetrics, DiarcStatus> {
    // SAFETY: as in `rig_mut`.
    unsafe {
        check_handle(
            p,
            PNEU_METRICS_ALIGN,
            |q| ptr::addr_of!((*q).magic),
            METRICS_MAGIC,
        )
    }
}

/// Initialise the simulated rig `Rig::<f32, 2>::paper_like()` with noise
/// seed `seed` in `storage` (`len` >= `sizeof` need, aligned to
/// [`PNEU_RIG_ALIGN`]). The handle is `(PneuRig *)storage`.
///
/// # Safety
/// `storage` must be null or point to `len` writable bytes reserved for the
/// handle.
#[no_mangle]
pub unsafe extern "C" fn pneu_rig_init_paper_like(
    storage: *mut c_void,
    len: usize,
    seed: u64,
) -> DiarcStatus {
    let slot = match check_storage::<PneuRig>(storage, len, PNEU_RIG_ALIGN) {
        Ok(s) => s,
        Err(e) => return e,
    };
    let value = PneuRig {
        magic: RIG_MAGIC,
        seed,
        rig: Rig::<f32, 2>::paper_like().with_seed(seed),
    };
    // SAFETY: checked non-null, aligned, large enough; reserved by the caller.
    unsafe { slot.write(value) };
    DiarcStatus::Ok
}

/// Read the rig's sensors (noise and quantisation), as the engine does
/// each period before the controller.
///
/// # Safety
/// `rig` as returned by [`pneu_rig_init_paper_like`] (or null); `out` null
/// or a writable `DiarcMeasurement`.
#[no_mangle]
pub unsafe extern "C" fn pneu_rig_measure(
    rig: *mut PneuRig,
    out: *mut DiarcMeasurement,
) -> DiarcStatus {
    if out.is_null() {
        return DiarcStatus::NullPointer;
    }
    if !aligned(out, align_of::<DiarcMeasurement>()) {
        return DiarcStatus::Misaligned;
    }
    // SAFETY: forwarded contract on `rig`.
    let r = match unsafe { rig_mut(rig) } {
        Ok(r) => r,
        Err(e) => return e,
    };
    // The engine sets the (here: zero) load before reading the sensors.
    r.rig.set_load_force(SVector::zeros());
    let m = DiarcMeasurement::from_measurement(&r.rig.measure());
    // SAFETY: non-null, aligned, writable by the contract.
    unsafe { out.write(m) };
    DiarcStatus::Ok
}

/// Advance the rig by one period (1 ms) with the commands `u[0..2]`, V.
///
/// # Safety
/// `rig` as in [`pneu_rig_measure`]; `u` null or two readable floats.
#[no_mangle]
pub unsafe extern "C" fn pneu_rig_step(rig: *mut PneuRig, u: *const f32) -> DiarcStatus {
    // SAFETY: forwarded contract: `u` is null or two readable floats.
    let u = match unsafe { read_in(u.cast::<[f32; 2]>()) } {
        Ok(u) => u,
        Err(e) => return e,
    };
    // SAFETY: forwarded contract on `rig`.
    match unsafe { rig_mut(rig) } {
        Ok(r) => {
            r.rig.step(&SVector::<f32, 2>::from(u));
            DiarcStatus::Ok
        }
        Err(e) => e,
    }
}

/// The reference 0.125 sin(2 pi 0.25 t) (SPEC 6 "sine-0.25") at `t` s,
/// evaluated as the Rust loop does (`Sine::<f32>::spec_025().at(t as f32)`).
///
/// # Safety
/// `out` null or a writable `DiarcReference`.
#[no_mangle]
pub unsafe extern "C" fn pneu_reference_sine025(t: f64, out: *mut DiarcReference) -> DiarcStatus {
    if out.is_null() {
        return DiarcStatus::NullPointer;
    }
    if !aligned(out, align_of::<DiarcReference>()) {
        return DiarcStatus::Misaligned;
    }
    let r = Sine::<f32>::spec_025().at(c(t));
    // SAFETY: non-null, aligned, writable by the contract.
    unsafe { out.write(DiarcReference::from_reference(&r)) };
    DiarcStatus::Ok
}

/// Initialise the metrics of a run on `rig` (its valve range and seed) in
/// `storage`, leaving out the first `settle_periods` periods (the Rust
/// firmware: 2000). The handle is `(PneuMetrics *)storage`.
///
/// # Safety
/// `storage` as in [`pneu_rig_init_paper_like`]; `rig` as in
/// [`pneu_rig_measure`].
#[no_mangle]
pub unsafe extern "C" fn pneu_metrics_init(
    storage: *mut c_void,
    len: usize,
    rig: *mut PneuRig,
    settle_periods: u32,
) -> DiarcStatus {
    let slot = match check_storage::<PneuMetrics>(storage, len, PNEU_METRICS_ALIGN) {
        Ok(s) => s,
        Err(e) => return e,
    };
    // SAFETY: forwarded contract on `rig`.
    let r = match unsafe { rig_mut(rig) } {
        Ok(r) => r,
        Err(e) => return e,
    };
    let setup = LoopSetup {
        seed: r.seed,
        periods: 0,
        settle_periods,
        period_us: 1_000,
    };
    let valve = r.rig.config().model.valve;
    let msetup = MetricsSetup {
        ts: TS,
        settle: setup.settle_s(),
        load_window: None,
        u_min: valve.command_min,
        u_max: valve.command_max,
    };
    let value = PneuMetrics {
        magic: METRICS_MAGIC,
        seed: r.seed,
        settle_periods,
        completed: true,
        summary: None,
        core: MetricsCore::new(msetup, &mut []),
    };
    // SAFETY: checked non-null, aligned, large enough; reserved by the caller.
    unsafe { slot.write(value) };
    DiarcStatus::Ok
}

/// Show the metrics period `k` (after the controller's step, before the
/// rig's): the reference, the commands `u[0..2]` and the rig's true state.
/// Returns `DIARC_STATUS_DIVERGED` (the run is over: stop the loop) when
/// the true state or a command is not finite or a piston is within 0.1 mm
/// of an end stop, as `pneu_sim::engine::run` does.
///
/// # Safety
/// `metrics`, `rig` as returned by their init functions (or null); `r`
/// null or readable; `u` null or two readable floats.
#[no_mangle]
pub unsafe extern "C" fn pneu_metrics_push(
    metrics: *mut PneuMetrics,
    k: u32,
    r: *const DiarcReference,
    rig: *mut PneuRig,
    u: *const f32,
) -> DiarcStatus {
    // SAFETY: forwarded contracts on `r` and `u`.
    let (r, u) = match unsafe { read_in(r) }.and_then(|r| {
        // SAFETY: as above.
        unsafe { read_in(u.cast::<[f32; 2]>()) }.map(|u| (r, u))
    }) {
        Ok(v) => v,
        Err(e) => return e,
    };
    // SAFETY: forwarded contracts on `metrics` and `rig` (two handles in
    // distinct storage).
    let (m, g) = match unsafe { metrics_mut(metrics) }
        .and_then(|m| unsafe { rig_mut(rig) }.map(|g| (m, g)))
    {
        Ok(v) => v,
        Err(e) => return e,
    };
    if !m.completed {
        return DiarcStatus::Diverged;
    }
    let u = SVector::<f32, 2>::from(u);
    let truth = g.rig.truth();
    let e = truth.x.add_scalar(-r.x);
    m.core
        .push(k as usize, r.xdot, &e, &u, g.rig.air_consumed());
    let half = g.rig.config().model.cylinder.half_stroke();
    let margin: f32 = c(pneu_sim::engine::STOP_MARGIN);
    if pneu_sim::engine::divergence(&truth, &u, half - margin).is_some() {
        m.completed = false;
        return DiarcStatus::Diverged;
    }
    DiarcStatus::Ok
}

/// The run is over: record the air used after the last rig step.
///
/// # Safety
/// As [`pneu_metrics_push`].
#[no_mangle]
pub unsafe extern "C" fn pneu_metrics_finish(
    metrics: *mut PneuMetrics,
    rig: *mut PneuRig,
) -> DiarcStatus {
    // SAFETY: forwarded contracts (distinct storage).
    let (m, g) = match unsafe { metrics_mut(metrics) }
        .and_then(|m| unsafe { rig_mut(rig) }.map(|g| (m, g)))
    {
        Ok(v) => v,
        Err(e) => return e,
    };
    m.core.set_air_end(g.rig.air_consumed());
    let s = m.core.summary();
    m.summary = Some(loop_metrics(&s, m.completed));
    DiarcStatus::Ok
}

/// The metrics of `pneu_sim::run_loop` (what `write_metrics` prints) from
/// the metrics core's summary.
pub fn loop_metrics(s: &Summary<f32, 2>, completed: bool) -> LoopMetrics<f32> {
    LoopMetrics::from_summary(s, completed)
}

/// Fixed buffer writer.
struct Buf<'a> {
    buf: &'a mut [u8],
    len: usize,
}

impl Write for Buf<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let b = s.as_bytes();
        let end = self.len + b.len();
        // Keep one byte for the NUL.
        if end >= self.buf.len() {
            return Err(core::fmt::Error);
        }
        self.buf
            .get_mut(self.len..end)
            .ok_or(core::fmt::Error)?
            .copy_from_slice(b);
        self.len = end;
        Ok(())
    }
}

/// Write the metrics line `metrics f32: seed=... air=.../...` (no newline,
/// NUL-terminated) of a finished run into `buf` (`len` bytes; 512 are
/// enough); `*written` (if not null) gets its length without the NUL.
/// The line is `pneu_sim::write_metrics`, the Rust firmware's.
///
/// # Safety
/// `metrics` as in [`pneu_metrics_push`]; `buf` null or `len` writable
/// bytes; `written` null or a writable `size_t`.
#[no_mangle]
pub unsafe extern "C" fn pneu_metrics_write(
    metrics: *mut PneuMetrics,
    buf: *mut c_char,
    len: usize,
    written: *mut usize,
) -> DiarcStatus {
    if buf.is_null() {
        return DiarcStatus::NullPointer;
    }
    // SAFETY: forwarded contract on `metrics`.
    let m = match unsafe { metrics_mut(metrics) } {
        Ok(m) => m,
        Err(e) => return e,
    };
    let Some(s) = m.summary else {
        return DiarcStatus::NotInitialized;
    };
    // SAFETY: `buf` is non-null and (contract) `len` writable bytes; u8 and
    // c_char have the same size and alignment.
    let out = unsafe { core::slice::from_raw_parts_mut(buf.cast::<u8>(), len) };
    let setup = LoopSetup {
        seed: m.seed,
        periods: s.periods,
        settle_periods: m.settle_periods,
        period_us: 1_000,
    };
    let mut w = Buf { buf: out, len: 0 };
    if write_metrics(&mut w, &setup, &s).is_err() {
        if let Some(b) = w.buf.first_mut() {
            *b = 0;
        }
        return DiarcStatus::StorageTooSmall;
    }
    let n = w.len;
    if let Some(b) = w.buf.get_mut(n) {
        *b = 0;
    }
    if !written.is_null() && aligned(written, align_of::<usize>()) {
        // SAFETY: non-null, aligned, writable by the contract.
        unsafe { written.write(n) };
    }
    DiarcStatus::Ok
}
