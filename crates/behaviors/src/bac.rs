//! The behavior applicability condition (BAC, SPEC §4).
//!
//! A BAC is the set of primitives active at a step, among the primitives in use. Read as an
//! N-bit vector over the N primitives in use, in canonical order with the first primitive as
//! the most significant bit, it is the table index of the paper. Its readable key joins the
//! active primitives' names in canonical order with `+` (`"ROF+AOS_L+AO_L"`); the BAC with
//! nothing active has the key `"none"`.

use crate::primitive::{Primitive, PrimitiveSet, UnknownPrimitiveError};
use std::fmt;

/// The key of the BAC with no primitive active.
pub const EMPTY_BAC_KEY: &str = "none";

/// A behavior applicability condition: which primitives are active.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Bac {
    active: PrimitiveSet,
}

impl Bac {
    /// The BAC of the given active primitives.
    pub fn new(active: PrimitiveSet) -> Bac {
        Bac { active }
    }

    /// The active primitives.
    pub fn active(self) -> PrimitiveSet {
        self.active
    }

    /// The table index over the primitives `in_use` (first in canonical order = most
    /// significant bit); active primitives outside `in_use` are not counted.
    pub fn index(self, in_use: PrimitiveSet) -> usize {
        // The members of `in_use` as bits, lowest (first in canonical order) first.
        let (mut members, active) = (in_use.bits(), self.active.bits());
        let mut index = 0;
        while members != 0 {
            let lowest = members & members.wrapping_neg();
            index = (index << 1) | usize::from(active & lowest != 0);
            members ^= lowest;
        }
        index
    }

    /// The BAC at table `index` over `in_use`; `None` when `index` has more bits than
    /// `in_use` has primitives.
    pub fn from_index(in_use: PrimitiveSet, index: usize) -> Option<Bac> {
        let width = in_use.len();
        if width < usize::BITS as usize && index >> width != 0 {
            return None;
        }
        let active = in_use
            .iter()
            .enumerate()
            .filter(|&(position, _)| index >> (width - 1 - position) & 1 == 1)
            .map(|(_, p)| p)
            .collect();
        Some(Bac { active })
    }

    /// The BAC of the mirror image (left ↔ right versions swapped).
    pub fn mirrored(self) -> Bac {
        Bac::new(self.active.mirrored())
    }

    /// How many primitives differ in activity between the two BACs.
    pub fn hamming_distance(self, other: Bac) -> u32 {
        self.active.symmetric_difference_len(other.active)
    }

    /// Reads a key such as `"ROF+AOS_L+AO_L"` or `"none"` (names case-insensitive, in
    /// canonical order, each at most once).
    pub fn parse_key(key: &str) -> Result<Bac, BacKeyError> {
        if key.trim().eq_ignore_ascii_case(EMPTY_BAC_KEY) {
            return Ok(Bac::default());
        }
        let mut active = PrimitiveSet::EMPTY;
        let mut last: Option<Primitive> = None;
        for name in key.split('+') {
            let primitive: Primitive = name.parse()?;
            if active.contains(primitive) {
                return Err(BacKeyError::Repeated(primitive));
            }
            if let Some(previous) = last.filter(|&previous| previous > primitive) {
                return Err(BacKeyError::OutOfOrder {
                    after: previous,
                    found: primitive,
                });
            }
            active.insert(primitive);
            last = Some(primitive);
        }
        Ok(Bac { active })
    }
}

impl fmt::Display for Bac {
    /// The readable key, e.g. `ROF+AOS_L+AO_L`, or `none`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.active.is_empty() {
            return f.write_str(EMPTY_BAC_KEY);
        }
        for (i, p) in self.active.iter().enumerate() {
            if i > 0 {
                f.write_str("+")?;
            }
            f.write_str(p.name())?;
        }
        Ok(())
    }
}

/// Why a BAC key could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BacKeyError {
    /// A name is not a primitive.
    #[error(transparent)]
    UnknownPrimitive(#[from] UnknownPrimitiveError),
    /// A primitive is named twice.
    #[error("{0} is named twice")]
    Repeated(Primitive),
    /// Names out of canonical order (the weights follow the key's order, so it is fixed).
    #[error(
        "{found} must come before {after} (canonical order: ROF, ROR, AOS_L, AOS_R, AO_L, AO_R, ROT_L, ROT_R, RONT_L, RONT_R, RON_L, RON_R, AON_L, AON_R)"
    )]
    OutOfOrder {
        /// The earlier name.
        after: Primitive,
        /// The name that should have come first.
        found: Primitive,
    },
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn first_primitive_is_most_significant_bit() {
        let in_use = PrimitiveSet::parse_types("ROF,AOS,AO").unwrap();
        let bac = Bac::new(PrimitiveSet::from_iter([Primitive::Rof, Primitive::AoR]));
        assert_eq!(bac.index(in_use), 0b10001);
        assert_eq!(Bac::from_index(in_use, 0b10001), Some(bac));
        assert_eq!(Bac::from_index(in_use, 0b100000), None);
        assert_eq!(bac.to_string(), "ROF+AO_R");
        assert_eq!(Bac::default().to_string(), "none");
    }

    #[test]
    fn keys_must_be_canonical() {
        assert_eq!(
            Bac::parse_key("rof+ao_l"),
            Ok(Bac::new(PrimitiveSet::from_iter([
                Primitive::Rof,
                Primitive::AoL
            ])))
        );
        assert_eq!(Bac::parse_key("NONE"), Ok(Bac::default()));
        assert!(matches!(
            Bac::parse_key("AO_L+ROF"),
            Err(BacKeyError::OutOfOrder { .. })
        ));
        assert!(matches!(
            Bac::parse_key("ROF+ROF"),
            Err(BacKeyError::Repeated(Primitive::Rof))
        ));
        assert!(matches!(
            Bac::parse_key("ROF+"),
            Err(BacKeyError::UnknownPrimitive(_))
        ));
    }

    proptest! {
        #[test]
        fn index_round_trips(in_use_bits in 0u16..(1 << 14), index in 0usize..(1 << 14)) {
            let in_use: PrimitiveSet = Primitive::ALL
                .into_iter()
                .filter(|p| in_use_bits >> p.index() & 1 == 1)
                .collect();
            let index = index % (1 << in_use.len());
            let bac = Bac::from_index(in_use, index).unwrap();
            prop_assert!(bac.active().is_subset(in_use));
            prop_assert_eq!(bac.index(in_use), index);
            prop_assert_eq!(Bac::parse_key(&bac.to_string()), Ok(bac));
        }
    }
}
