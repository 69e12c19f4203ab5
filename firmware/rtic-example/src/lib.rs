//! Shared by both skeletons: the sensor conversions of docs/firmware.md and
//! the stand-ins for a board's drivers.
//!
//! Units at the controller: positions m from mid-stroke, velocities m/s,
//! pressures Pa absolute, commands V in [0, 10].
#![no_std]

use nalgebra::SVector;
use pneu_model::Measurement;

/// Encoder resolution, m per count (a 1 um linear encoder).
pub const M_PER_COUNT: f32 = 1e-6;
/// Encoder count at mid-stroke (set at homing).
pub const COUNT_MID: i32 = 0;
/// Pressure sensor: 0.5..4.5 V over 0..10 bar *gauge* (e.g. a ratiometric
/// transducer), so Pa gauge = (v - 0.5) * 10e5 / 4.0.
pub const P_V_ZERO: f32 = 0.5;
/// Pa per volt of the pressure sensor.
pub const P_PA_PER_V: f32 = 10.0e5 / 4.0;
/// Ambient pressure, Pa (the controller wants absolute pressures).
pub const P_ATM: f32 = 101_325.0;
/// Velocity filter: first-order low-pass of the encoder difference, time
/// constant tau = 2 ms at Ts = 1 ms: alpha = Ts / (tau + Ts).
pub const VEL_ALPHA: f32 = 1.0 / 3.0;
/// The sample period, s.
pub const TS: f32 = 1e-3;

/// Encoder counts to m from mid-stroke.
pub fn counts_to_m(counts: i32) -> f32 {
    (counts.wrapping_sub(COUNT_MID)) as f32 * M_PER_COUNT
}

/// Pressure sensor volts to Pa absolute.
pub fn volts_to_pa_abs(v: f32) -> f32 {
    (v - P_V_ZERO) * P_PA_PER_V + P_ATM
}

/// Velocity from the encoder: a filtered difference (placeholder until the
/// state estimator lands).
#[derive(Copy, Clone, Default)]
pub struct VelocityFilter {
    last: Option<i32>,
    v: f32,
}

impl VelocityFilter {
    /// One sample: counts in, m/s out.
    pub fn update(&mut self, counts: i32) -> f32 {
        if let Some(last) = self.last {
            let raw = counts.wrapping_sub(last) as f32 * M_PER_COUNT / TS;
            self.v += VEL_ALPHA * (raw - self.v);
        }
        self.last = Some(counts);
        self.v
    }
}

/// The raw readings of one period (what a board's drivers deliver).
#[derive(Copy, Clone, Default)]
pub struct Raw {
    /// Encoder counts per axis.
    pub counts: [i32; 2],
    /// Pressure sensor volts: chamber a per axis.
    pub va: [f32; 2],
    /// Chamber b per axis.
    pub vb: [f32; 2],
    /// Supply.
    pub vs: f32,
}

/// Convert one period's raw readings.
pub fn measurement(raw: &Raw, vel: &mut [VelocityFilter; 2]) -> Measurement<f32, 2> {
    let mut m = Measurement::<f32, 2> {
        x: SVector::zeros(),
        xdot: SVector::zeros(),
        pa: SVector::zeros(),
        pb: SVector::zeros(),
        p_supply: 0.0,
    };
    for (i, v) in vel.iter_mut().enumerate() {
        m.x[i] = counts_to_m(raw.counts[i]);
        m.xdot[i] = v.update(raw.counts[i]);
        m.pa[i] = volts_to_pa_abs(raw.va[i]);
        m.pb[i] = volts_to_pa_abs(raw.vb[i]);
    }
    m.p_supply = volts_to_pa_abs(raw.vs);
    m
}

/// Stand-in for the board's ADC and encoder drivers (reads mid-stroke at
/// 3.5 bar absolute in both chambers, 6 bar supply).
pub fn read_sensors() -> Raw {
    let v = |p_abs: f32| (p_abs - P_ATM) / P_PA_PER_V + P_V_ZERO;
    Raw {
        counts: [COUNT_MID; 2],
        va: [v(3.5e5); 2],
        vb: [v(3.5e5); 2],
        vs: v(6.0e5),
    }
}

/// Stand-in for the valve driver (a DAC or PWM channel per valve, 0..10 V).
pub fn write_valves(u: &[f32; 2]) {
    core::hint::black_box(u);
}
