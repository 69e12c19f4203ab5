//! # pneu-model: the physics of a pneumatic servo axis
//!
//! Plant physics for the pneu project (docs/model.md sections 1, 2 and 7), written
//! once and used by both the simulated rig and the controller:
//!
//! * [`gas`]: the orifice flow law (docs/model.md §2.4, paper Eq. 10) with its
//!   choked, subsonic and laminar branches and reverse flow.
//! * [`cylinder`]: chamber volumes (Eq. 7) and heat-transfer areas (Eq. 9).
//! * [`thermo`]: the polytropic temperature estimate (Eq. 6) and the
//!   pressure rate of a chamber (docs/model.md §2.3).
//! * [`valve`]: the valve opening map as a data table and its inverse
//!   (docs/model.md §2.5), and the areas of the four flow paths.
//! * [`pressure`]: the controller's load-pressure terms q_L and F_p (Eq. 4).
//! * [`friction`]: the smooth Coulomb sign S_f and the Stribeck curve.
//! * [`rig`]: the simulated multi-axis rig (docs/model.md §2.7).
//! * [`measurement`]: the rig's sensor output [`Measurement`], the seam
//!   between plant and controller.
//!
//! `#![no_std]`, no allocator; every type is generic over the scalar
//! (`T: RealField + Copy`), so firmware runs f32 and analysis f64 through the
//! same code. nalgebra's `libm-force` makes host and firmware use the same
//! math library.
//!
//! ## Choices (where the paper is silent or had to be adapted)
//! * The flow law takes the caller's temperature for reverse flow
//!   ([`Gas::mass_flux`], as the reference vectors do); the rig uses
//!   [`Gas::path_flux`], which takes the temperature of the true upstream side.
//! * Bad physical inputs give defined values, never NaN: non-positive
//!   pressures give no flow, a non-positive pressure ratio gives the supply
//!   temperature.
//! * The rig's friction is exact stick-slip instead of tanh smoothing at
//!   1e-4 m/s (the limit of that smoothing; the smoothing itself is too stiff
//!   for an explicit integrator): see [`rig`].
//! * End stops are inelastic (see [`rig`]).
//! * The valve map's inverse gives the centre for demands at or below the
//!   leakage area and the full opening above the table.
//!
//! ## Example
//! ```
//! use pneu_model::{Rig, Measurement};
//! use nalgebra::Vector2;
//! let mut rig = Rig::<f64, 2>::paper_like().with_seed(7);
//! for _ in 0..100 {
//!     rig.step(&Vector2::new(6.0, 6.0)); // open both valves towards chamber a
//! }
//! let m: Measurement<f64, 2> = rig.measure();
//! assert!(m.x[0] > 0.0 && m.x[1] > 0.0);
//! ```
//!
//! ## Feature `serde`
//! Optional (off by default; no_std and no allocator either way):
//! `Serialize` and `Deserialize` for every configuration type (the module `serde_array`
//! writes the per-axis arrays `[X; N]`).
//! Files use the Rust field names; enum values are snake_case
//! (`"stribeck"`, `"ideal_gas"`, `"desired"`); an unknown (e.g. misspelt)
//! field is an error naming it. Values are read as written: check them with
//! the type's `validate()` (the constructors do).
#![no_std]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod cylinder;
pub mod error;
pub mod friction;
pub mod gas;
pub mod measurement;
pub mod model;
pub mod noise;
mod num;
pub mod pressure;
pub mod rig;
#[cfg(feature = "serde")]
pub mod serde_array;
pub mod thermo;
pub mod valve;

pub use cylinder::Cylinder;
pub use error::Error;
pub use friction::{smooth_sign, smooth_sign_derivative};
pub use gas::{FlowLaw, Gas};
pub use measurement::Measurement;
pub use model::PlantModel;
pub use num::{c as convert, clamp, sqrt};
pub use pressure::{known_pressure_term, load_flow, ChamberConditions, PathCoefficients};
pub use rig::{
    AxisSnapshot, AxisTruth, FrictionModel, Integrator, Rig, RigConfig, Sensors, Thermodynamics,
};
pub use thermo::{chamber_pressure_rate, polytropic_temperature, PolytropicLaw};
pub use valve::{PortAreas, ValveMap};

/// The scalar types the crate works with (f32 and f64).
pub trait Real: nalgebra::RealField + Copy {}
impl<T: nalgebra::RealField + Copy> Real for T {}
