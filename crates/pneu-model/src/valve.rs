//! The proportional 5/3 valve: its opening map (docs/model.md §2.5, paper Fig. 2) and
//! the effective areas of its four flow paths for a command.

use crate::error::{check, Error};
use crate::num::{c, clamp};
use nalgebra::RealField;

/// Most points a valve table can hold.
pub const MAX_POINTS: usize = 16;

/// Effective opening area against spool offset |u - u0|, as a monotone
/// piecewise-linear table (data, not code: a user with a measured valve
/// replaces it). The first point is the centre (offset 0) and its area is
/// the leakage area that every closed path keeps.
///
/// With the `serde` feature it is written as `{ offsets, areas, centre,
/// command_min, command_max }` (the table's points only) and read through
/// [`ValveMap::new`], so a table read from a file is validated.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ValveMap<T> {
    offsets: [T; MAX_POINTS],
    areas: [T; MAX_POINTS],
    len: usize,
    /// Centre command u0, V (5 V for the MPYE).
    pub centre: T,
    /// Lowest command, V (0 V).
    pub command_min: T,
    /// Highest command, V (10 V).
    pub command_max: T,
}

impl<T: RealField + Copy> ValveMap<T> {
    /// The docs/model.md §2.5 default table of the FESTO MPYE-5-1/8-HF: leakage 2e-7 m^2,
    /// overlap to 0.15 V, full effective opening 1.2e-5 m^2 at 5 V off centre;
    /// commands 0..10 V around 5 V.
    pub fn paper() -> Self {
        let offsets = [0.0, 0.15, 1.0, 2.0, 3.0, 4.0, 5.0];
        let areas = [2e-7, 2e-7, 2.2e-6, 4.9e-6, 7.6e-6, 1.0e-5, 1.2e-5];
        let mut o = [T::zero(); MAX_POINTS];
        let mut a = [T::zero(); MAX_POINTS];
        for i in 0..offsets.len() {
            o[i] = c(offsets[i]);
            a[i] = c(areas[i]);
        }
        Self {
            offsets: o,
            areas: a,
            len: offsets.len(),
            centre: c(5.0),
            command_min: T::zero(),
            command_max: c(10.0),
        }
    }

    /// A table from points: `offsets` (V from centre) start at 0 and increase
    /// strictly, `areas` (m^2) are non-negative and do not decrease.
    pub fn new(
        offsets: &[T],
        areas: &[T],
        centre: T,
        command_min: T,
        command_max: T,
    ) -> Result<Self, Error> {
        if offsets.len() != areas.len() || offsets.len() < 2 || offsets.len() > MAX_POINTS {
            return Err(Error::TableSize("valve_map"));
        }
        let mut o = [T::zero(); MAX_POINTS];
        let mut a = [T::zero(); MAX_POINTS];
        o[..offsets.len()].copy_from_slice(offsets);
        a[..areas.len()].copy_from_slice(areas);
        let map = Self {
            offsets: o,
            areas: a,
            len: offsets.len(),
            centre,
            command_min,
            command_max,
        };
        map.validate()?;
        Ok(map)
    }

    /// Check the table and the command range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.len < 2 || self.len > MAX_POINTS {
            return Err(Error::TableSize("valve_map"));
        }
        for i in 0..self.len {
            check::finite(self.offsets[i], "valve_map.offsets")?;
            check::non_negative(self.areas[i], "valve_map.areas")?;
        }
        if self.offsets[0] != T::zero() {
            return Err(Error::OutOfRange("valve_map.offsets"));
        }
        for i in 1..self.len {
            if !(self.offsets[i] > self.offsets[i - 1]) {
                return Err(Error::NotMonotone("valve_map.offsets"));
            }
            if self.areas[i] < self.areas[i - 1] {
                return Err(Error::NotMonotone("valve_map.areas"));
            }
        }
        if !(self.areas[self.len - 1] > self.areas[0]) {
            return Err(Error::NotMonotone("valve_map.areas"));
        }
        check::finite(self.centre, "valve_map.centre")?;
        check::finite(self.command_min, "valve_map.command_min")?;
        check::finite(self.command_max, "valve_map.command_max")?;
        if !(self.command_min < self.centre && self.centre < self.command_max) {
            return Err(Error::OutOfRange("valve_map.centre"));
        }
        Ok(())
    }

    /// The table's offsets (V).
    pub fn offsets(&self) -> &[T] {
        &self.offsets[..self.len]
    }

    /// The table's areas (m^2).
    pub fn areas(&self) -> &[T] {
        &self.areas[..self.len]
    }

    /// The same valve with every area scaled by `gain` (a valve whose flow
    /// gain differs from the datasheet's).
    pub fn scaled(&self, gain: T) -> Self {
        let mut m = *self;
        for a in m.areas.iter_mut().take(self.len) {
            *a *= gain;
        }
        m
    }

    /// Leakage area of a closed path (the table's value at the centre).
    pub fn leakage_area(&self) -> T {
        self.areas[0]
    }

    /// Full effective opening (the table's last area).
    pub fn full_area(&self) -> T {
        self.areas[self.len - 1]
    }

    /// Largest offset in the table (V).
    pub fn full_offset(&self) -> T {
        self.offsets[self.len - 1]
    }

    /// Effective area of an open path at spool offset |u - u0| (linear between
    /// points, constant beyond the ends; NaN gives the leakage area).
    pub fn area(&self, offset: T) -> T {
        let o = clamp(offset.abs(), T::zero(), self.full_offset());
        for i in 1..self.len {
            if o <= self.offsets[i] {
                let (o0, o1) = (self.offsets[i - 1], self.offsets[i]);
                let (a0, a1) = (self.areas[i - 1], self.areas[i]);
                return a0 + (a1 - a0) * (o - o0) / (o1 - o0);
            }
        }
        self.full_area()
    }

    /// The inverse map u_map^-1: the smallest offset |u - u0| whose area is
    /// `area`, on the table's monotone part. A demand at or below the leakage
    /// area gives offset 0 (the centre); above the full opening, or
    /// non-finite, the full offset.
    pub fn offset_for_area(&self, area: T) -> T {
        if area <= self.areas[0] {
            return T::zero();
        }
        for i in 1..self.len {
            let (a0, a1) = (self.areas[i - 1], self.areas[i]);
            if area <= a1 && a1 > a0 {
                let (o0, o1) = (self.offsets[i - 1], self.offsets[i]);
                return o0 + (o1 - o0) * (area - a0) / (a1 - a0);
            }
        }
        self.full_offset()
    }

    /// Clamp a command to the valve's range; NaN gives the centre.
    pub fn clamp_command(&self, u: T) -> T {
        if u.is_finite() {
            clamp(u, self.command_min, self.command_max)
        } else {
            self.centre
        }
    }

    /// Effective areas of the four paths at spool position `u` (V).
    ///
    /// For u > u0 supply -> a and b -> exhaust open with `area(|u - u0|)`;
    /// for u < u0 a -> exhaust and supply -> b. The closed paths keep the
    /// leakage area.
    pub fn port_areas(&self, u: T) -> PortAreas<T> {
        let du = u - self.centre;
        let open = self.area(du);
        let leak = self.leakage_area();
        if du > T::zero() {
            PortAreas::towards_a(open, leak)
        } else if du < T::zero() {
            PortAreas::towards_b(open, leak)
        } else {
            PortAreas::uniform(leak)
        }
    }

    /// Areas of the two paths that open for `u` with the closed paths taken
    /// as shut: the controller's nominal model (docs/model.md §4.4 neglects the
    /// leakage of the closed paths; its estimator offset theta_2 absorbs it).
    pub fn open_port_areas(&self, u: T) -> PortAreas<T> {
        let du = u - self.centre;
        let open = self.area(du);
        if du >= T::zero() {
            PortAreas::towards_a(open, T::zero())
        } else {
            PortAreas::towards_b(open, T::zero())
        }
    }
}

/// Effective areas (m^2) of the valve's four flow paths.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PortAreas<T> {
    /// Supply -> chamber a.
    pub supply_a: T,
    /// Chamber a -> exhaust.
    pub a_exhaust: T,
    /// Supply -> chamber b.
    pub supply_b: T,
    /// Chamber b -> exhaust.
    pub b_exhaust: T,
}

impl<T: RealField + Copy> PortAreas<T> {
    /// Opened towards chamber a (u > u0): supply -> a and b -> exhaust at
    /// `open`, the other two paths at `closed` (their leakage, or 0).
    #[inline]
    pub fn towards_a(open: T, closed: T) -> Self {
        Self {
            supply_a: open,
            a_exhaust: closed,
            supply_b: closed,
            b_exhaust: open,
        }
    }

    /// Opened towards chamber b (u < u0): a -> exhaust and supply -> b at
    /// `open`, the other two at `closed`.
    #[inline]
    pub fn towards_b(open: T, closed: T) -> Self {
        Self {
            supply_a: closed,
            a_exhaust: open,
            supply_b: open,
            b_exhaust: closed,
        }
    }

    /// Every path at the same area (the centred valve's leakage).
    #[inline]
    pub fn uniform(area: T) -> Self {
        Self {
            supply_a: area,
            a_exhaust: area,
            supply_b: area,
            b_exhaust: area,
        }
    }

    /// Every path shut.
    pub fn closed() -> Self {
        let z = T::zero();
        Self {
            supply_a: z,
            a_exhaust: z,
            supply_b: z,
            b_exhaust: z,
        }
    }

    /// Every area multiplied by `k`.
    pub fn scaled(&self, k: T) -> Self {
        Self {
            supply_a: self.supply_a * k,
            a_exhaust: self.a_exhaust * k,
            supply_b: self.supply_b * k,
            b_exhaust: self.b_exhaust * k,
        }
    }
}

#[cfg(feature = "serde")]
mod serde_impl {
    use super::{ValveMap, MAX_POINTS};
    use core::fmt;
    use core::marker::PhantomData;
    use nalgebra::RealField;
    use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
    use serde::ser::{Serialize, SerializeStruct, Serializer};

    impl<T: RealField + Copy + Serialize> Serialize for ValveMap<T> {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let mut st = serializer.serialize_struct("ValveMap", 5)?;
            st.serialize_field("offsets", self.offsets())?;
            st.serialize_field("areas", self.areas())?;
            st.serialize_field("centre", &self.centre)?;
            st.serialize_field("command_min", &self.command_min)?;
            st.serialize_field("command_max", &self.command_max)?;
            st.end()
        }
    }

    /// Up to `MAX_POINTS` values and how many there are.
    #[derive(Copy, Clone)]
    struct Points<T> {
        values: [T; MAX_POINTS],
        len: usize,
    }

    struct PointsVisitor<T>(PhantomData<T>);

    impl<'de, T: RealField + Copy + Deserialize<'de>> Visitor<'de> for PointsVisitor<T> {
        type Value = Points<T>;

        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write!(f, "a list of at most {MAX_POINTS} numbers")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
            let mut p = Points {
                values: [T::zero(); MAX_POINTS],
                len: 0,
            };
            while p.len < MAX_POINTS {
                match seq.next_element::<T>()? {
                    Some(v) => {
                        if let Some(slot) = p.values.get_mut(p.len) {
                            *slot = v;
                        }
                        p.len += 1;
                    }
                    None => return Ok(p),
                }
            }
            let mut extra = 0usize;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                extra += 1;
            }
            if extra > 0 {
                return Err(de::Error::invalid_length(MAX_POINTS + extra, &self));
            }
            Ok(p)
        }
    }

    impl<'de, T: RealField + Copy + Deserialize<'de>> Deserialize<'de> for Points<T> {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            deserializer.deserialize_seq(PointsVisitor(PhantomData))
        }
    }

    #[derive(serde::Deserialize)]
    #[serde(
        deny_unknown_fields,
        rename = "ValveMap",
        bound(deserialize = "T: RealField + Copy + Deserialize<'de>")
    )]
    struct Raw<T> {
        offsets: Points<T>,
        areas: Points<T>,
        centre: T,
        command_min: T,
        command_max: T,
    }

    impl<'de, T: RealField + Copy + Deserialize<'de>> Deserialize<'de> for ValveMap<T> {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            let r = Raw::<T>::deserialize(deserializer)?;
            let offsets = r.offsets.values.get(..r.offsets.len).unwrap_or(&[]);
            let areas = r.areas.values.get(..r.areas.len).unwrap_or(&[]);
            ValveMap::new(offsets, areas, r.centre, r.command_min, r.command_max)
                .map_err(de::Error::custom)
        }
    }
}
