//! A family of rigs around a nominal one, sampled with a seed: the rigs a
//! robustness claim (or a robust tuning) is made over.
//!
//! [`RigFamily::paper`] is issue 16's documented family around
//! `RigConfig::paper_like()`: valve natural frequency 80-250 Hz, damping
//! 0.5-0.9, measurement delay 0-1 period, supply 5-7 bar absolute, payload
//! 0-4 kg per axis, Coulomb and static friction 0.5-1.5x, valve gain
//! +-10 %. Every range is sampled uniformly; the valve, payload, friction
//! and gain are drawn per axis, the supply and the delay per rig.
//! Static friction is drawn independently of Coulomb friction and then
//! raised to the Coulomb friction where it came out lower (the rig's friction
//! law needs `F_s >= F_c`).
//!
//! Draw `k` of seed `s` ([`RigFamily::sample`]) is reproducible and
//! independent of every other draw: the generator is seeded from `(s, k)`.

use pneu_model::RigConfig;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A closed range `[lo, hi]`, sampled uniformly.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Range {
    /// `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    fn sample(&self, u: f64) -> f64 {
        self.lo + (self.hi - self.lo) * u
    }

    fn check(&self, field: &str) -> Result<(), String> {
        if !(self.lo.is_finite() && self.hi.is_finite() && self.lo <= self.hi) {
            return Err(format!(
                "{field}: need finite lo <= hi, got [{}, {}]",
                self.lo, self.hi
            ));
        }
        Ok(())
    }
}

/// Ranges of the rig parameters around a nominal rig.
#[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigFamily {
    /// Valve (spool) natural frequency, Hz.
    pub valve_frequency: Range,
    /// Valve damping ratio.
    pub valve_damping: Range,
    /// Measurement delay, whole periods (inclusive).
    pub delay: (usize, usize),
    /// Supply pressure, Pa absolute.
    pub supply_pressure: Range,
    /// Payload added to the nominal moving mass, kg.
    pub payload: Range,
    /// Factor on the nominal Coulomb friction.
    pub coulomb_scale: Range,
    /// Factor on the nominal static friction.
    pub stiction_scale: Range,
    /// Factor on the nominal valve gain.
    pub valve_gain_scale: Range,
}

/// One rig drawn from a family: its configuration and measurement delay.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RigDraw<const N: usize> {
    /// The rig.
    pub config: RigConfig<f64, N>,
    /// Measurement delay on every signal, periods.
    pub delay: usize,
    /// The family seed.
    pub seed: u64,
    /// The index of the draw.
    pub k: u64,
}

impl RigFamily {
    /// Issue 16's family around `paper_like()` (see the module docs).
    pub const fn paper() -> Self {
        Self {
            valve_frequency: Range::new(80.0, 250.0),
            valve_damping: Range::new(0.5, 0.9),
            delay: (0, 1),
            supply_pressure: Range::new(5e5, 7e5),
            payload: Range::new(0.0, 4.0),
            coulomb_scale: Range::new(0.5, 1.5),
            stiction_scale: Range::new(0.5, 1.5),
            valve_gain_scale: Range::new(0.9, 1.1),
        }
    }

    /// Check every range (names the field).
    pub fn validate(&self) -> Result<(), String> {
        self.valve_frequency.check("valve_frequency")?;
        self.valve_damping.check("valve_damping")?;
        self.supply_pressure.check("supply_pressure")?;
        self.payload.check("payload")?;
        self.coulomb_scale.check("coulomb_scale")?;
        self.stiction_scale.check("stiction_scale")?;
        self.valve_gain_scale.check("valve_gain_scale")?;
        if self.delay.0 > self.delay.1 {
            return Err(format!(
                "delay: need lo <= hi, got [{}, {}]",
                self.delay.0, self.delay.1
            ));
        }
        if !(self.valve_frequency.lo > 0.0) {
            return Err("valve_frequency: must be > 0".into());
        }
        if !(self.valve_damping.lo > 0.0) {
            return Err("valve_damping: must be > 0".into());
        }
        if !(self.payload.lo >= 0.0) {
            return Err("payload: must be >= 0".into());
        }
        for (r, f) in [
            (self.coulomb_scale, "coulomb_scale"),
            (self.stiction_scale, "stiction_scale"),
            (self.valve_gain_scale, "valve_gain_scale"),
        ] {
            if !(r.lo >= 0.0) {
                return Err(format!("{f}: must be >= 0"));
            }
        }
        Ok(())
    }

    /// Draw `k` of seed `seed` around `nominal` (every other field of the
    /// nominal rig, sensors included, is kept). Errors name the field of
    /// an invalid range or of the drawn rig.
    pub fn sample<const N: usize>(
        &self,
        nominal: &RigConfig<f64, N>,
        seed: u64,
        k: u64,
    ) -> Result<RigDraw<N>, String> {
        self.validate()?;
        let mix = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17)
            ^ k.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(mix);
        let mut u = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut config = *nominal;
        let span = (self.delay.1 - self.delay.0 + 1) as f64;
        let delay = self.delay.0 + ((u() * span) as usize).min(self.delay.1 - self.delay.0);
        config.model.supply_pressure = self.supply_pressure.sample(u());
        for a in config.axes.iter_mut() {
            a.valve_frequency = self.valve_frequency.sample(u());
            a.valve_damping = self.valve_damping.sample(u());
            a.mass += self.payload.sample(u());
            a.coulomb *= self.coulomb_scale.sample(u());
            a.stiction = (a.stiction * self.stiction_scale.sample(u())).max(a.coulomb);
            a.valve_gain *= self.valve_gain_scale.sample(u());
        }
        config
            .validate()
            .map_err(|e| format!("drawn rig {k} of seed {seed}: {e}"))?;
        Ok(RigDraw {
            config,
            delay,
            seed,
            k,
        })
    }
}

impl Default for RigFamily {
    fn default() -> Self {
        Self::paper()
    }
}
