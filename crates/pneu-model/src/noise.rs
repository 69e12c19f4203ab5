//! Seeded, deterministic sensor noise.
//!
//! The generator is xoshiro256++ from `rand_xoshiro` (seeded through
//! SplitMix64 by `seed_from_u64`). Gaussian samples use the Box-Muller
//! transform computed in f64 through nalgebra's math (libm with
//! `libm-force`), so a f32 rig and a f64 rig with the same seed see the same
//! noise sequence, and host and firmware agree bit for bit.

use nalgebra::ComplexField;
use rand_xoshiro::rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A seeded source of standard normal samples.
#[derive(Clone, Debug)]
pub struct Noise {
    rng: Xoshiro256PlusPlus,
    spare: Option<f64>,
}

impl Noise {
    /// A generator from a 64-bit seed.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// One standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let radius = ComplexField::sqrt(-2.0 * ComplexField::ln(u1));
        let angle = 2.0 * core::f64::consts::PI * u2;
        // sin and cos from one argument reduction: the same bits as the
        // two calls (libm's sincos takes their branches).
        let (sin, cos) = ComplexField::sin_cos(angle);
        self.spare = Some(radius * sin);
        radius * cos
    }
}
