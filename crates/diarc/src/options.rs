//! Options of the inner law beyond the paper, passed next to the
//! [`crate::DiarcConfig`] ([`crate::Diarc::with_options`],
//! [`crate::Controller::with_options`]); the extended controller
//! ([`crate::extended`]) sets them. [`LawOptions::paper`] (the default) is
//! the paper's law: [`crate::Diarc::new`] uses it.

use crate::error::{check, Error};
use nalgebra::RealField;

/// The velocity in the regressor `phi1 = [-v, -S_f(v), 1]` of Step 1's
/// model compensation (the estimator always regresses on the measured
/// velocity: it identifies the physics).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum CompensationVelocity {
    /// The paper (docs/model.md §4.1): the measured velocity `xd`. The calculable
    /// derivative then contains `theta1_2 S_f'(xd) xdd_hat`, a model
    /// acceleration that is wrong whenever the piston sticks.
    #[default]
    Measured,
    /// Desired compensation (Yao's DCARC): the reference velocity `xd_d`,
    /// so the friction feed-forward follows the reference (it is zero while
    /// the reference rests and points the way the reference moves at a
    /// start) and its derivative `theta1_2 S_f'(xd_d) xdd_d` is known exactly.
    /// While the reference rests, the model acceleration `xdd_hat` of
    /// docs/model.md §4.3 leaves the Coulomb term out as well (a piston held by static
    /// friction). See [`crate::extended`] for why and for the stability
    /// argument.
    Desired,
}

/// The options of the inner law that the paper does not have (see
/// [`crate::extended`], sections 1 and 2).
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LawOptions<T> {
    /// The velocity at which Step 1 evaluates the model compensation
    /// `phi1^T theta1_hat` (paper: the measured velocity; see
    /// [`CompensationVelocity`]).
    pub compensation_velocity: CompensationVelocity,
    /// Speed below which the theta1 estimator holds, m/s (`>= 0`; paper: 0,
    /// always adapting). See [`crate::estimation::AxisEstimator::update_gated`].
    pub estimation_min_speed: T,
    /// Periods over which the axes' estimator updates are spread
    /// (`1..=64`; paper: 1, every axis's estimators every period). With a
    /// stride `k`, axis `i`'s two RLS estimators update on the periods
    /// `n` with `n mod k = i mod k` only, each discretised at `k Ts`
    /// (`Ts` the sample period); in the other periods its estimates hold
    /// (rates 0) while its regressor filters still run at `Ts`. With
    /// `k = N` exactly one axis adapts per period, which cuts the RLS
    /// updates' share of every period, the worst one included, to `1/N`
    /// (the filters still run on every axis; docs/cost.md, "Estimator
    /// updates spread over the axes").
    #[cfg_attr(feature = "serde", serde(default = "paper_stride"))]
    pub estimation_stride: u32,
}

/// The largest [`LawOptions::estimation_stride`].
pub const MAX_ESTIMATION_STRIDE: u32 = 64;

#[cfg(feature = "serde")]
fn paper_stride() -> u32 {
    1
}

impl<T: RealField + Copy> LawOptions<T> {
    /// The paper's law: [`CompensationVelocity::Measured`], the estimator
    /// never held (`estimation_min_speed` 0), every axis's estimators
    /// updated every period (`estimation_stride` 1).
    pub fn paper() -> Self {
        Self {
            compensation_velocity: CompensationVelocity::Measured,
            estimation_min_speed: T::zero(),
            estimation_stride: 1,
        }
    }

    /// Check the fields; the error names the offending one.
    pub fn validate(&self) -> Result<(), Error> {
        check::non_negative(self.estimation_min_speed, "estimation_min_speed")?;
        if !(1..=MAX_ESTIMATION_STRIDE).contains(&self.estimation_stride) {
            return Err(Error::OutOfRange("estimation_stride"));
        }
        Ok(())
    }
}

impl<T: RealField + Copy> Default for LawOptions<T> {
    fn default() -> Self {
        Self::paper()
    }
}
