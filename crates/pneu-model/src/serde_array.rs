//! Serde for fixed-size arrays `[X; N]` with a const-generic `N` (serde's
//! derive supports only literal lengths): written as a sequence of `N`
//! elements; reading checks that there are exactly `N` (an error like
//! "invalid length 3, expected an array of 2 elements").
//!
//! Use on a field as `#[serde(with = "pneu_model::serde_array")]`, or wrap
//! the array in [`Array`] (a value that is itself `Serialize` and
//! `Deserialize`, e.g. for nested arrays). Elements must be `Copy` (every
//! configuration type of the workspace is). Enabled by the `serde` feature.

use core::fmt;
use core::marker::PhantomData;
use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::ser::{Serialize, SerializeTuple, Serializer};

/// Write `a` as a sequence of `N` elements.
pub fn serialize<S: Serializer, X: Serialize, const N: usize>(
    a: &[X; N],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut t = serializer.serialize_tuple(N)?;
    for x in a {
        t.serialize_element(x)?;
    }
    t.end()
}

/// Read a sequence of exactly `N` elements.
pub fn deserialize<'de, D: Deserializer<'de>, X: Deserialize<'de> + Copy, const N: usize>(
    deserializer: D,
) -> Result<[X; N], D::Error> {
    deserializer.deserialize_tuple(N, ArrayVisitor::<X, N>(PhantomData))
}

/// An `[X; N]` that is `Serialize` and `Deserialize` (as a sequence of
/// exactly `N` elements).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Array<X, const N: usize>(pub [X; N]);

impl<X: Serialize, const N: usize> Serialize for Array<X, N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serialize(&self.0, serializer)
    }
}

impl<'de, X: Deserialize<'de> + Copy, const N: usize> Deserialize<'de> for Array<X, N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserialize(deserializer).map(Array)
    }
}

struct ArrayVisitor<X, const N: usize>(PhantomData<X>);

impl<'de, X: Deserialize<'de> + Copy, const N: usize> Visitor<'de> for ArrayVisitor<X, N> {
    type Value = [X; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out: Option<[X; N]> = None;
        for i in 0..N {
            let x: X = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
            match out.as_mut() {
                Some(a) => {
                    if let Some(slot) = a.get_mut(i) {
                        *slot = x;
                    }
                }
                // The first element fills the array; the others overwrite.
                None => out = Some([x; N]),
            }
        }
        let mut extra = 0usize;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(N + extra, &self));
        }
        match out {
            Some(a) => Ok(a),
            // N = 0: the empty array.
            None => <[X; N]>::try_from(&[][..]).map_err(|_| de::Error::invalid_length(0, &self)),
        }
    }
}
