//! The sensor output of the rig, [`Measurement`]: the seam between plant
//! and controller (the rig produces it, every controller consumes it).

use nalgebra::{RealField, SVector};

/// What the sensors report in one period: the seam between plant and
/// controller. Positions from mid-stroke (m), velocities (m/s), absolute
/// chamber pressures (Pa) and the supply pressure (Pa).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Measurement<T: RealField + Copy, const N: usize> {
    /// Positions x_i, m.
    pub x: SVector<T, N>,
    /// Velocities xd_i, m/s.
    pub xdot: SVector<T, N>,
    /// Chamber a pressures p_a,i, Pa.
    pub pa: SVector<T, N>,
    /// Chamber b pressures p_b,i, Pa.
    pub pb: SVector<T, N>,
    /// Supply pressure p_s, Pa.
    pub p_supply: T,
}
