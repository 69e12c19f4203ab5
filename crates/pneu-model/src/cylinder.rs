//! Cylinder geometry: chamber volumes (paper Eq. 7) and heat-transfer areas (Eq. 9).

use crate::error::{check, Error};
use crate::num::c;
use nalgebra::RealField;

/// A rodless double-acting cylinder. Positions are measured from mid-stroke.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Cylinder<T> {
    /// Piston area A, m^2 (both sides: rodless).
    pub area: T,
    /// Bore D, m (for the wall area of the heat transfer).
    pub bore: T,
    /// Stroke L, m; the piston moves in [-L/2, L/2].
    pub stroke: T,
    /// Dead volume of chamber a, V_a0, m^3.
    pub dead_volume_a: T,
    /// Dead volume of chamber b, V_b0, m^3.
    pub dead_volume_b: T,
}

impl<T: RealField + Copy> Cylinder<T> {
    /// FESTO DGC-25-500 with the docs/model.md §7 values (A = 4.908e-4 m^2, D = 25 mm,
    /// L = 0.5 m, V_a0 = 2.5e-5 m^3, V_b0 = 5e-5 m^3).
    pub fn paper() -> Self {
        Self {
            area: c(4.908e-4),
            bore: c(0.025),
            stroke: c(0.5),
            dead_volume_a: c(2.5e-5),
            dead_volume_b: c(5e-5),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.area, "area")?;
        check::positive(self.bore, "bore")?;
        check::positive(self.stroke, "stroke")?;
        check::positive(self.dead_volume_a, "dead_volume_a")?;
        check::positive(self.dead_volume_b, "dead_volume_b")?;
        Ok(())
    }

    /// Half the stroke, the end-stop position.
    pub fn half_stroke(&self) -> T {
        self.stroke * c(0.5)
    }

    /// Chamber volumes (V_a, V_b) at position `x`: V_a = V_a0 + A (L/2 + x),
    /// V_b = V_b0 + A (L/2 - x). `x` is clamped to the stroke first, so the
    /// volumes are never below the dead volumes.
    pub fn volumes(&self, x: T) -> (T, T) {
        let (la, lb) = self.chamber_lengths(x);
        (
            self.dead_volume_a + self.area * la,
            self.dead_volume_b + self.area * lb,
        )
    }

    /// Heat-transfer areas (S_a, S_b) at position `x`:
    /// S = 2A + pi D (L/2 +- x).
    pub fn heat_areas(&self, x: T) -> (T, T) {
        let (la, lb) = self.chamber_lengths(x);
        let two_a = self.area * c(2.0);
        let circ = T::pi() * self.bore;
        (two_a + circ * la, two_a + circ * lb)
    }

    fn chamber_lengths(&self, x: T) -> (T, T) {
        let h = self.half_stroke();
        let x = crate::num::clamp(x, -h, h);
        (h + x, h - x)
    }
}
