//! The nominal physical model of one axis (docs/model.md §7): what the controller
//! believes and what the rig is built from.

use crate::cylinder::Cylinder;
use crate::error::{check, Error};
use crate::gas::Gas;
use crate::num::c;
use crate::valve::ValveMap;
use nalgebra::RealField;

/// Physical parameters of one pneumatic axis at their nominal values.
#[derive(Copy, Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        deny_unknown_fields,
        bound(
            serialize = "T: RealField + Copy + serde::Serialize",
            deserialize = "T: RealField + Copy + serde::Deserialize<'de>"
        )
    )
)]
pub struct PlantModel<T> {
    /// Moving mass M, kg.
    pub mass: T,
    /// Cylinder geometry.
    pub cylinder: Cylinder<T>,
    /// Gas constants and the flow law.
    pub gas: Gas<T>,
    /// Convective heat-transfer coefficient h, W/(m^2 K).
    pub heat_transfer: T,
    /// Nominal supply pressure p_s, Pa absolute.
    pub supply_pressure: T,
    /// Polytropic exponent n_p of the temperature estimate (1.35).
    pub polytropic_exponent: T,
    /// Valve opening map (docs/model.md §2.5).
    pub valve: ValveMap<T>,
}

impl<T: RealField + Copy> PlantModel<T> {
    /// The docs/model.md §7 values: M = 2.6 kg, DGC-25-500, air, h = 60 W/(m^2 K),
    /// p_s = 7e5 Pa, n_p = 1.35, the MPYE table.
    pub fn paper() -> Self {
        Self {
            mass: c(2.6),
            cylinder: Cylinder::paper(),
            gas: Gas::paper(),
            heat_transfer: c(60.0),
            supply_pressure: c(7e5),
            polytropic_exponent: c(1.35),
            valve: ValveMap::paper(),
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<(), Error> {
        check::positive(self.mass, "mass")?;
        self.cylinder.validate()?;
        self.gas.validate()?;
        check::non_negative(self.heat_transfer, "heat_transfer")?;
        check::positive(self.supply_pressure, "supply_pressure")?;
        if !(self.supply_pressure > self.gas.p_exhaust) {
            return Err(Error::OutOfRange("supply_pressure"));
        }
        check::inside(
            self.polytropic_exponent,
            T::one(),
            c(2.0),
            "polytropic_exponent",
        )?;
        self.valve.validate()?;
        Ok(())
    }
}
