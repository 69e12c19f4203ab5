//! The results of the law's Steps 1-3 ([`crate::law`]): the errors, the
//! terms of p_Ld and q_Ld and the valve demand. Data only, shared by
//! [`crate::law`] (which computes them) and [`crate::controller`] (which
//! reports them in its diagnostics), so neither module imports the other
//! both ways.

use nalgebra::{RealField, SVector};

/// The smooth Coulomb shape S_f(v) = (2/pi) atan(1000 v) of the velocities
/// the law uses in one period, evaluated once ([`crate::Diarc::coulomb_shapes`]).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CoulombShapes<T: RealField + Copy, const N: usize> {
    /// S_f(xd) of the measured velocity (the estimator's regressor, xdd_hat).
    pub measured: SVector<T, N>,
    /// The velocity of Step 1's model compensation (measured, or the
    /// reference's with desired compensation).
    pub compensation_velocity: SVector<T, N>,
    /// S_f of it.
    pub compensation: SVector<T, N>,
}

/// The errors of docs/model.md §3 (Eqs. 12-15).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SyncErrors<T: RealField + Copy, const N: usize> {
    /// Tracking error e = x - x_d.
    pub e: SVector<T, N>,
    /// Velocity error ed = xd - xd_d.
    pub e_dot: SVector<T, N>,
    /// Synchronization error sigma = T e.
    pub sigma: SVector<T, N>,
    /// Coupled position error E = e + beta∘(T^T Z).
    pub e_c: SVector<T, N>,
    /// Its derivative Ed = ed + beta∘(T^T sigma).
    pub e_c_dot: SVector<T, N>,
    /// Sliding variable r = Ed + Lambda∘E.
    pub r: SVector<T, N>,
}

/// The four parts of p_Ld (Eqs. 19, 23, 28), Pa; they sum to p_Ld.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadPressureTerms<T: RealField + Copy, const N: usize> {
    /// p_Lda1 = [-phi1^T theta1_hat + M (xdd_d - beta∘(G ed) - Lambda∘Ed)
    /// - K_sigma∘(T^T sigma)] / A: adaptive model compensation.
    pub model: SVector<T, N>,
    /// p_Lda2 = -dc1_hat / A: fast dynamic compensation.
    pub compensation: SVector<T, N>,
    /// p_Lds1 = -K_p∘r / A: linear feedback (E7).
    pub feedback: SVector<T, N>,
    /// p_Lds2 = -(h1^2 / (4 eta1))∘r / A: nonlinear robust feedback.
    pub robust: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> LoadPressureTerms<T, N> {
    /// p_Ld, the sum of the terms.
    pub fn total(&self) -> SVector<T, N> {
        self.model + self.compensation + self.feedback + self.robust
    }
}

/// Step 1: the desired load pressure p_Ld and the errors it was built from.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadPressureDemand<T: RealField + Copy, const N: usize> {
    /// e, sigma, E, Ed, r.
    pub errors: SyncErrors<T, N>,
    /// p_Ld, Pa.
    pub p_ld: SVector<T, N>,
    /// Its parts.
    pub terms: LoadPressureTerms<T, N>,
}

/// The calculable derivative of p_Ld (docs/model.md §4.3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadPressureRate<T: RealField + Copy, const N: usize> {
    /// pdot_Ldc, Pa/s.
    pub pdot_ldc: SVector<T, N>,
    /// The model acceleration xdd_hat = (A pL + phi1^T theta1_hat) / M, m/s^2.
    pub xddot_hat: SVector<T, N>,
}

/// The seven parts of q_Ld (Eqs. 30, 33, 36, 37), Pa/s; they sum to q_Ld.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadFlowTerms<T: RealField + Copy, const N: usize> {
    /// -A r: the coupling term of the backstepping (cancels r^T A e_p).
    pub coupling: SVector<T, N>,
    /// -F_p: the known compression and heat-transfer term.
    pub known: SVector<T, N>,
    /// -phi2^T theta2_hat = -theta2_hat: the estimated offset.
    pub offset: SVector<T, N>,
    /// +pdot_Ldc: the calculable derivative of p_Ld.
    pub feedforward: SVector<T, N>,
    /// -K_q∘e_p: linear pressure feedback.
    pub feedback: SVector<T, N>,
    /// -dc2_hat: fast dynamic compensation.
    pub compensation: SVector<T, N>,
    /// -(h2^2 / (4 eta2))∘e_p: nonlinear robust feedback.
    pub robust: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> LoadFlowTerms<T, N> {
    /// q_Ld, the sum of the terms.
    pub fn total(&self) -> SVector<T, N> {
        self.coupling
            + self.known
            + self.offset
            + self.feedforward
            + self.feedback
            + self.compensation
            + self.robust
    }
}

/// Step 2: the desired load flow q_Ld.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LoadFlowDemand<T: RealField + Copy, const N: usize> {
    /// Pressure error e_p = pL - p_Ld, Pa.
    pub e_p: SVector<T, N>,
    /// q_Ld, Pa/s.
    pub q_ld: SVector<T, N>,
    /// Its parts.
    pub terms: LoadFlowTerms<T, N>,
}

/// Which pair of valve paths Step 3 opens.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ValveDirection {
    /// q_Ld >= 0: supply -> a and b -> exhaust (u >= u0).
    TowardsA,
    /// q_Ld < 0: a -> exhaust and supply -> b (u < u0).
    TowardsB,
}

/// Step 3: the valve command.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ValveDemand<T: RealField + Copy, const N: usize> {
    /// Command u, V, clamped to the valve's range ([0, 10] V).
    pub u: SVector<T, N>,
    /// The command before the clamp, `u0 +- u_map^-1(A_v)`, V.
    pub u_unclamped: SVector<T, N>,
    /// Effective area demanded of the open paths, m^2, before the valve map
    /// and the clamp (it can exceed the full opening). A demand the model
    /// cannot size (zero or non-finite denominator) is reported as the full
    /// opening; a negative denominator (the open paths would move pL the
    /// wrong way, only possible with pa or pb above supply) as 0.
    pub area: SVector<T, N>,
    /// The direction chosen by the sign of q_Ld.
    pub direction: [ValveDirection; N],
    /// Per axis: q_Ld was not finite and the valve was centred.
    pub invalid: [bool; N],
}
