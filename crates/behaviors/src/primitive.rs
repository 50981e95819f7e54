//! The 14 behavior primitives, their 8 types, and sets of primitives (SPEC §3).
//!
//! The canonical order is the paper's: ROF, ROR, AOS_L, AOS_R, AO_L, AO_R, ROT_L, ROT_R,
//! RONT_L, RONT_R, RON_L, RON_R, AON_L, AON_R. It fixes the bit order of a BAC (the first
//! primitive is its most significant bit, see [`crate::Bac`]) and the order of weights in a
//! controller file. Names parse case-insensitively; they print in upper case.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which half of the front a sided primitive looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Angles 0° … +90° (robot frame, positive = left).
    Left,
    /// Angles −90° … 0°.
    Right,
}

impl Side {
    /// The other side.
    pub fn mirrored(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// One behavior primitive, under its paper name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Primitive {
    /// Repulse obstacles front.
    #[serde(rename = "ROF")]
    Rof,
    /// Repulse obstacles rear.
    #[serde(rename = "ROR")]
    Ror,
    /// Attract open space, left.
    #[serde(rename = "AOS_L")]
    AosL,
    /// Attract open space, right.
    #[serde(rename = "AOS_R")]
    AosR,
    /// Attract obstacles, left.
    #[serde(rename = "AO_L")]
    AoL,
    /// Attract obstacles, right.
    #[serde(rename = "AO_R")]
    AoR,
    /// Repulse obstacles tangent, left.
    #[serde(rename = "ROT_L")]
    RotL,
    /// Repulse obstacles tangent, right.
    #[serde(rename = "ROT_R")]
    RotR,
    /// Repulse obstacle normal tangent, left.
    #[serde(rename = "RONT_L")]
    RontL,
    /// Repulse obstacle normal tangent, right.
    #[serde(rename = "RONT_R")]
    RontR,
    /// Repulse obstacle normal, left.
    #[serde(rename = "RON_L")]
    RonL,
    /// Repulse obstacle normal, right.
    #[serde(rename = "RON_R")]
    RonR,
    /// Attract obstacle normal, left.
    #[serde(rename = "AON_L")]
    AonL,
    /// Attract obstacle normal, right.
    #[serde(rename = "AON_R")]
    AonR,
}

impl Primitive {
    /// How many primitives there are.
    pub const COUNT: usize = 14;

    /// All primitives in canonical order.
    pub const ALL: [Primitive; Primitive::COUNT] = [
        Primitive::Rof,
        Primitive::Ror,
        Primitive::AosL,
        Primitive::AosR,
        Primitive::AoL,
        Primitive::AoR,
        Primitive::RotL,
        Primitive::RotR,
        Primitive::RontL,
        Primitive::RontR,
        Primitive::RonL,
        Primitive::RonR,
        Primitive::AonL,
        Primitive::AonR,
    ];

    /// The paper name, e.g. `"AOS_L"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; Primitive::COUNT] = [
            "ROF", "ROR", "AOS_L", "AOS_R", "AO_L", "AO_R", "ROT_L", "ROT_R", "RONT_L", "RONT_R",
            "RON_L", "RON_R", "AON_L", "AON_R",
        ];
        NAMES[self.index()]
    }

    /// Position in the canonical order, 0 … 13.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The primitive at canonical position `index`, if any.
    pub fn from_index(index: usize) -> Option<Primitive> {
        Primitive::ALL.get(index).copied()
    }

    /// The type this primitive is a version of.
    pub fn kind(self) -> PrimitiveType {
        use Primitive::*;
        match self {
            Rof => PrimitiveType::Rof,
            Ror => PrimitiveType::Ror,
            AosL | AosR => PrimitiveType::Aos,
            AoL | AoR => PrimitiveType::Ao,
            RotL | RotR => PrimitiveType::Rot,
            RontL | RontR => PrimitiveType::Ront,
            RonL | RonR => PrimitiveType::Ron,
            AonL | AonR => PrimitiveType::Aon,
        }
    }

    /// The side a sided primitive looks at; `None` for ROF and ROR.
    pub fn side(self) -> Option<Side> {
        use Primitive::*;
        match self {
            Rof | Ror => None,
            AosL | AoL | RotL | RontL | RonL | AonL => Some(Side::Left),
            AosR | AoR | RotR | RontR | RonR | AonR => Some(Side::Right),
        }
    }

    /// The same type on the other side (ROF and ROR are their own mirror).
    pub fn mirrored(self) -> Primitive {
        match self.side() {
            None => self,
            Some(side) => self.kind().version(side.mirrored()),
        }
    }
}

impl fmt::Display for Primitive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the 14 primitives.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown primitive {name:?} (valid: {})", valid_names(Primitive::ALL.iter().map(|p| p.name())))]
#[non_exhaustive]
pub struct UnknownPrimitiveError {
    /// The name as given.
    pub name: String,
}

impl FromStr for Primitive {
    type Err = UnknownPrimitiveError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Primitive::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| UnknownPrimitiveError {
                name: name.to_string(),
            })
    }
}

/// One of the 8 primitive types; each sided type brings both its versions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum PrimitiveType {
    /// Repulse obstacles front.
    Rof,
    /// Repulse obstacles rear.
    Ror,
    /// Attract open space.
    Aos,
    /// Attract obstacles.
    Ao,
    /// Repulse obstacles tangent.
    Rot,
    /// Repulse obstacle normal tangent.
    Ront,
    /// Repulse obstacle normal.
    Ron,
    /// Attract obstacle normal.
    Aon,
}

impl PrimitiveType {
    /// All types in canonical order.
    pub const ALL: [PrimitiveType; 8] = [
        PrimitiveType::Rof,
        PrimitiveType::Ror,
        PrimitiveType::Aos,
        PrimitiveType::Ao,
        PrimitiveType::Rot,
        PrimitiveType::Ront,
        PrimitiveType::Ron,
        PrimitiveType::Aon,
    ];

    /// The paper name, e.g. `"AOS"`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 8] = ["ROF", "ROR", "AOS", "AO", "ROT", "RONT", "RON", "AON"];
        NAMES[self as usize]
    }

    /// What it does, in words: `"attract open space"`.
    pub fn description(self) -> &'static str {
        const DESCRIPTIONS: [&str; 8] = [
            "repulse obstacles front",
            "repulse obstacles rear",
            "attract open space",
            "attract obstacles",
            "repulse obstacles tangent",
            "repulse obstacle normal tangent",
            "repulse obstacle normal",
            "attract obstacle normal",
        ];
        DESCRIPTIONS[self as usize]
    }

    /// The primitives of this type: one for ROF and ROR, left then right otherwise.
    pub fn versions(self) -> &'static [Primitive] {
        // Sided types sit in canonical order as (L, R) pairs starting at index 2.
        match self {
            PrimitiveType::Rof => &Primitive::ALL[0..1],
            PrimitiveType::Ror => &Primitive::ALL[1..2],
            sided => {
                let left = 2 * (sided as usize) - 2;
                &Primitive::ALL[left..left + 2]
            }
        }
    }

    /// The version of a sided type on `side`; ROF and ROR ignore the side.
    pub fn version(self, side: Side) -> Primitive {
        match (self.versions(), side) {
            ([single], _) => *single,
            ([left, _], Side::Left) => *left,
            (versions, _) => versions[versions.len() - 1],
        }
    }
}

impl fmt::Display for PrimitiveType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is not one of the 8 primitive types.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown primitive type {name:?} (valid: {})", valid_names(PrimitiveType::ALL.iter().map(|t| t.name())))]
#[non_exhaustive]
pub struct UnknownTypeError {
    /// The name as given.
    pub name: String,
}

impl FromStr for PrimitiveType {
    type Err = UnknownTypeError;

    fn from_str(name: &str) -> Result<Self, Self::Err> {
        PrimitiveType::ALL
            .into_iter()
            .find(|t| t.name().eq_ignore_ascii_case(name.trim()))
            .ok_or_else(|| UnknownTypeError {
                name: name.to_string(),
            })
    }
}

fn valid_names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    names.collect::<Vec<_>>().join(", ")
}

/// Why a list of types could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SelectionError {
    /// A name is not a type.
    #[error(transparent)]
    UnknownType(#[from] UnknownTypeError),
    /// The list names no type at all.
    #[error("no primitive type selected (valid: {})", valid_names(PrimitiveType::ALL.iter().map(|t| t.name())))]
    Empty,
}

/// A set of primitives, iterated in canonical order.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct PrimitiveSet {
    /// Bit `i` set when the primitive of canonical index `i` is in the set.
    bits: u16,
}

impl PrimitiveSet {
    /// No primitive.
    pub const EMPTY: PrimitiveSet = PrimitiveSet { bits: 0 };

    /// All 14 primitives.
    pub const ALL: PrimitiveSet = PrimitiveSet {
        bits: (1 << Primitive::COUNT) - 1,
    };

    /// Every version of every given type.
    pub fn from_types(types: impl IntoIterator<Item = PrimitiveType>) -> PrimitiveSet {
        types
            .into_iter()
            .flat_map(|t| t.versions().iter().copied())
            .collect()
    }

    /// Reads a comma-separated list of type names, e.g. `"ROF,AOS,AO"` (case-insensitive,
    /// blanks around names ignored, repeats allowed).
    pub fn parse_types(text: &str) -> Result<PrimitiveSet, SelectionError> {
        let set = text
            .split(',')
            .filter(|name| !name.trim().is_empty())
            .map(PrimitiveType::from_str)
            .collect::<Result<Vec<_>, _>>()
            .map(PrimitiveSet::from_types)?;
        if set.is_empty() {
            return Err(SelectionError::Empty);
        }
        Ok(set)
    }

    /// The set with every primitive replaced by its left ↔ right mirror.
    pub fn mirrored(self) -> PrimitiveSet {
        self.iter().map(Primitive::mirrored).collect()
    }

    /// Whether `primitive` is in the set.
    pub fn contains(self, primitive: Primitive) -> bool {
        self.bits & (1 << primitive.index()) != 0
    }

    /// This set with `primitive` added.
    pub fn with(self, primitive: Primitive) -> PrimitiveSet {
        PrimitiveSet {
            bits: self.bits | (1 << primitive.index()),
        }
    }

    /// Adds `primitive`.
    pub fn insert(&mut self, primitive: Primitive) {
        *self = self.with(primitive);
    }

    /// The primitives in both sets.
    pub fn intersection(self, other: PrimitiveSet) -> PrimitiveSet {
        PrimitiveSet {
            bits: self.bits & other.bits,
        }
    }

    /// The primitives of `self` not in `other`.
    pub fn difference(self, other: PrimitiveSet) -> PrimitiveSet {
        PrimitiveSet {
            bits: self.bits & !other.bits,
        }
    }

    /// Whether every primitive of `self` is in `other`.
    pub fn is_subset(self, other: PrimitiveSet) -> bool {
        self.bits & !other.bits == 0
    }

    /// Bit `i` set when the primitive of canonical index `i` is in the set.
    pub(crate) fn bits(self) -> u16 {
        self.bits
    }

    /// How many primitives are in exactly one of the two sets.
    pub fn symmetric_difference_len(self, other: PrimitiveSet) -> u32 {
        (self.bits ^ other.bits).count_ones()
    }

    /// Number of primitives in the set.
    pub fn len(self) -> usize {
        self.bits.count_ones() as usize
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.bits == 0
    }

    /// The primitives in canonical order.
    pub fn iter(self) -> impl Iterator<Item = Primitive> {
        // Lowest set bit first: canonical order, one step per member. Past the last member
        // the index is 16, which `from_index` refuses.
        let mut bits = self.bits;
        std::iter::from_fn(move || {
            let index = bits.trailing_zeros() as usize;
            bits &= bits.wrapping_sub(1);
            Primitive::from_index(index)
        })
    }

    /// The position of `primitive` among the set's members, if it is one.
    pub fn position(self, primitive: Primitive) -> Option<usize> {
        self.contains(primitive).then(|| {
            let below = (1u16 << primitive.index()) - 1;
            (self.bits & below).count_ones() as usize
        })
    }
}

impl FromIterator<Primitive> for PrimitiveSet {
    fn from_iter<I: IntoIterator<Item = Primitive>>(iter: I) -> Self {
        iter.into_iter()
            .fold(PrimitiveSet::EMPTY, PrimitiveSet::with)
    }
}

impl fmt::Display for PrimitiveSet {
    /// The names in canonical order, separated by `", "`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(p.name())?;
        }
        Ok(())
    }
}

impl fmt::Debug for PrimitiveSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_follow_canonical_order() {
        for (i, p) in Primitive::ALL.into_iter().enumerate() {
            assert_eq!(p.index(), i);
            assert_eq!(Primitive::from_index(i), Some(p));
            assert_eq!(p.name().to_lowercase().parse::<Primitive>(), Ok(p));
            assert_eq!(p.mirrored().mirrored(), p);
            assert_eq!(p.mirrored().kind(), p.kind());
        }
        assert_eq!(Primitive::from_index(14), None);
        assert_eq!(Primitive::RontL.mirrored(), Primitive::RontR);
        assert_eq!(Primitive::Rof.mirrored(), Primitive::Rof);
    }

    #[test]
    fn types_bring_both_versions() {
        assert_eq!(PrimitiveType::Rof.versions(), &[Primitive::Rof]);
        assert_eq!(PrimitiveType::Ror.versions(), &[Primitive::Ror]);
        assert_eq!(
            PrimitiveType::Aon.versions(),
            &[Primitive::AonL, Primitive::AonR]
        );
        let all: PrimitiveSet = PrimitiveSet::from_types(PrimitiveType::ALL);
        assert_eq!(all, PrimitiveSet::ALL);
        for t in PrimitiveType::ALL {
            assert!(t.versions().iter().all(|p| p.kind() == t));
        }
    }

    #[test]
    fn parse_types_selects_versions_in_canonical_order() {
        let set = PrimitiveSet::parse_types(" ao, rof ,AOS,AO").unwrap();
        let names: Vec<_> = set.iter().map(Primitive::name).collect();
        assert_eq!(names, ["ROF", "AOS_L", "AOS_R", "AO_L", "AO_R"]);
        assert_eq!(set.position(Primitive::AoL), Some(3));
        assert_eq!(set.position(Primitive::RotL), None);
    }

    #[test]
    fn unknown_type_lists_the_valid_names() {
        let err = PrimitiveSet::parse_types("ROF,FOO").unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown primitive type \"FOO\" (valid: ROF, ROR, AOS, AO, ROT, RONT, RON, AON)"
        );
        assert_eq!(PrimitiveSet::parse_types(" , "), Err(SelectionError::Empty));
        let err = "AO_X".parse::<Primitive>().unwrap_err();
        assert!(err.to_string().contains("valid: ROF, ROR, AOS_L"), "{err}");
    }
}
