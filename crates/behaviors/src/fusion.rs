//! The fusion primitive: one weight vector per BAC, and the fused heading (SPEC §4).
//!
//! Output: V = normalise(Σ s_i·v_i) over the active primitives in use, with the weights s of
//! the step's BAC. A zero V is possible (everything cancels, or all weights are 0); it means
//! "go straight on" at run time and is left to the caller to interpret.
//!
//! Configuration: `min_steps` (default [`DEFAULT_MIN_STEPS`] = 10): a BAC seen in training
//! for fewer steps is not trusted on its own. Entries without a step count are hand-set and
//! always trusted.
//!
//! Fallback, for a BAC that is absent or seen fewer than `min_steps` steps: the neighbour is
//! the trusted BAC nearest in Hamming distance (ties: the most-seen; when several are still
//! tied, all of them, their weights averaged — a choice by table order would not be
//! mirror-symmetric); if no BAC is trusted, the most-seen one serves. Primitives active in
//! both take the neighbour's weights; a primitive active only now takes its mean weight over
//! all BACs of the table where it is active (1 if none). The BAC with nothing active needs no
//! weights and never falls back.

use crate::bac::Bac;
use crate::evaluator::Outputs;
use crate::goal::Goal;
use crate::primitive::{Primitive, PrimitiveSet};
use crate::vector::normalize;

/// The default for `min_steps`.
pub const DEFAULT_MIN_STEPS: u64 = 10;

/// The weights learned (or set by hand) for one BAC.
#[derive(Debug, Clone, PartialEq)]
pub struct BacWeights {
    /// One non-negative weight per active primitive, in canonical order.
    pub weights: Vec<f64>,
    /// Training steps spent in this BAC; `None` for hand-set weights (always trusted).
    pub steps: Option<u64>,
}

impl BacWeights {
    /// Steps as a count for comparisons: hand-set weights count as seen forever.
    fn seen(&self) -> u64 {
        self.steps.unwrap_or(u64::MAX)
    }
}

/// Why weights could not be stored for a BAC.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WeightsError {
    /// The BAC names a primitive the fusion primitive does not use.
    #[error("primitive {primitive} is not in use (in use: {in_use})")]
    NotInUse {
        /// The offending primitive.
        primitive: Primitive,
        /// The primitives in use.
        in_use: PrimitiveSet,
    },
    /// Not one weight per active primitive.
    #[error("expected {expected} (one per active primitive), got {found}")]
    WrongCount {
        /// Number of active primitives.
        expected: usize,
        /// Number of weights given.
        found: usize,
    },
    /// A weight is NaN or infinite.
    #[error("weight is not a finite number ({value})")]
    NotFinite {
        /// Position among the weights.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A weight is below zero.
    #[error("negative weight {value}")]
    Negative {
        /// Position among the weights.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The BAC already has weights.
    #[error("BAC {0} already has weights")]
    Duplicate(Bac),
}

impl WeightsError {
    /// The position among the weights the error is about, if it is about one weight.
    pub fn weight_index(&self) -> Option<usize> {
        match self {
            WeightsError::NotFinite { index, .. } | WeightsError::Negative { index, .. } => {
                Some(*index)
            }
            _ => None,
        }
    }
}

/// Where the weights of a step came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightsFrom {
    /// The step's own BAC (trusted, or the most-seen when none is trusted).
    Own,
    /// A neighbouring BAC (the fallback of the module header).
    Neighbour(Bac),
    /// The table is empty: every primitive weighs 1.
    Untrained,
}

impl WeightsFrom {
    /// Whether the step ran on weights other than its own BAC's.
    pub fn is_fallback(self) -> bool {
        self != WeightsFrom::Own
    }
}

/// The weights chosen for one BAC.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedWeights {
    /// Weight per primitive, by canonical index; 0 for primitives not active.
    pub weights: [f64; Primitive::COUNT],
    /// Where they came from.
    pub from: WeightsFrom,
}

impl ResolvedWeights {
    /// The weights of `bac`'s active primitives, in its canonical order (the order of a
    /// learning sample's vectors).
    pub fn of_active(&self, bac: Bac) -> Vec<f64> {
        bac.active()
            .iter()
            .map(|p| self.weights[p.index()])
            .collect()
    }
}

/// The fused result of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fused {
    /// normalise(Σ s_i·v_i): unit length, or zero.
    pub vector: [f64; 2],
    /// The step's BAC.
    pub bac: Bac,
    /// Where the weights came from.
    pub weights_from: WeightsFrom,
}

/// One row of the table, with its sort key (see [`FusionPrimitive::table_key`]).
#[derive(Debug, Clone, PartialEq)]
struct Entry {
    key: u16,
    bac: Bac,
    weights: BacWeights,
}

/// A fusion primitive: its primitives in use, its BAC → weights table, and its goal.
#[derive(Debug, Clone, PartialEq)]
pub struct FusionPrimitive {
    primitives: PrimitiveSet,
    min_steps: u64,
    goal: Option<Goal>,
    /// Sorted by table index.
    table: Vec<Entry>,
}

impl FusionPrimitive {
    /// An empty fusion primitive over `primitives`, without a goal.
    pub fn new(primitives: PrimitiveSet, min_steps: u64) -> FusionPrimitive {
        FusionPrimitive {
            primitives,
            min_steps,
            goal: None,
            table: Vec::new(),
        }
    }

    /// This fusion primitive with `goal` (`None`: it never hands over).
    pub fn with_goal(mut self, goal: Option<Goal>) -> FusionPrimitive {
        self.goal = goal;
        self
    }

    /// The mirror image: left ↔ right versions swapped in the primitives, every BAC and its
    /// weights, and the goal; step counts kept.
    pub fn mirrored(&self) -> FusionPrimitive {
        let mut mirror = FusionPrimitive::new(self.primitives.mirrored(), self.min_steps)
            .with_goal(self.goal.map(Goal::mirrored));
        for e in &self.table {
            let bac = e.bac.mirrored();
            // Weights follow the mirrored BAC's canonical order.
            let weights = bac
                .active()
                .iter()
                .map(|p| {
                    let at = e.bac.active().position(p.mirrored()).unwrap_or(0);
                    e.weights.weights[at]
                })
                .collect();
            mirror
                .insert(bac, weights, e.weights.steps)
                .unwrap_or_else(|_| unreachable!("a mirrored table is as valid as its original"));
        }
        mirror
    }

    /// The primitives in use.
    pub fn primitives(&self) -> PrimitiveSet {
        self.primitives
    }

    /// Fewest training steps for a BAC to be trusted on its own.
    pub fn min_steps(&self) -> u64 {
        self.min_steps
    }

    /// The goal whose achievement ends this node.
    pub fn goal(&self) -> Option<&Goal> {
        self.goal.as_ref()
    }

    /// Stores the weights of `bac` (one per active primitive in canonical order, finite and
    /// non-negative) and its training step count (`None` = hand-set).
    pub fn insert(
        &mut self,
        bac: Bac,
        weights: Vec<f64>,
        steps: Option<u64>,
    ) -> Result<(), WeightsError> {
        if let Some(primitive) = bac.active().iter().find(|&p| !self.primitives.contains(p)) {
            return Err(WeightsError::NotInUse {
                primitive,
                in_use: self.primitives,
            });
        }
        if weights.len() != bac.active().len() {
            return Err(WeightsError::WrongCount {
                expected: bac.active().len(),
                found: weights.len(),
            });
        }
        for (index, &value) in weights.iter().enumerate() {
            if !value.is_finite() {
                return Err(WeightsError::NotFinite { index, value });
            }
            if value < 0.0 {
                return Err(WeightsError::Negative { index, value });
            }
        }
        let key = self.table_key(bac);
        let slot = match self.table.binary_search_by_key(&key, |e| e.key) {
            Ok(_) => return Err(WeightsError::Duplicate(bac)),
            Err(slot) => slot,
        };
        let weights = BacWeights { weights, steps };
        self.table.insert(slot, Entry { key, bac, weights });
        Ok(())
    }

    /// The table, in table-index order.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = (Bac, &BacWeights)> {
        self.table.iter().map(|e| (e.bac, &e.weights))
    }

    /// The weights stored for `bac`, if any.
    pub fn get(&self, bac: Bac) -> Option<&BacWeights> {
        self.find(bac).map(|e| &e.weights)
    }

    /// The mean weight of `primitive` over the table's BACs where it is active (1 if none).
    pub fn mean_weight(&self, primitive: Primitive) -> f64 {
        let (sum, count) = self
            .table
            .iter()
            .filter_map(|e| {
                e.bac
                    .active()
                    .position(primitive)
                    .map(|i| e.weights.weights[i])
            })
            .fold((0.0, 0u32), |(sum, count), w| (sum + w, count + 1));
        if count == 0 {
            1.0
        } else {
            sum / f64::from(count)
        }
    }

    /// The weights a step in `bac` uses, with the fallback of the module header.
    pub fn resolve(&self, bac: Bac) -> ResolvedWeights {
        let own = self
            .find(bac)
            .filter(|own| own.weights.seen() >= self.min_steps || bac.active().is_empty());
        let sources: Vec<&Entry> = match own {
            Some(own) => vec![own],
            None if bac.active().is_empty() => Vec::new(),
            None => self.neighbours(bac),
        };
        let mut weights = [0.0; Primitive::COUNT];
        for p in bac.active().iter() {
            // The sources' weights of the primitives active now (the mean over tied
            // neighbours that have it); those no source has take their mean weight.
            let (sum, count) = sources
                .iter()
                .filter_map(|e| e.bac.active().position(p).map(|i| e.weights.weights[i]))
                .fold((0.0, 0u32), |(sum, count), w| (sum + w, count + 1));
            weights[p.index()] = if count == 0 {
                self.mean_weight(p)
            } else {
                sum / f64::from(count)
            };
        }
        let from = match sources.first() {
            Some(first) if first.bac == bac => WeightsFrom::Own,
            Some(first) => WeightsFrom::Neighbour(first.bac),
            None if bac.active().is_empty() => WeightsFrom::Own,
            None => WeightsFrom::Untrained,
        };
        ResolvedWeights { weights, from }
    }

    /// Fuses the active primitives of `outputs` that are in use.
    pub fn fuse(&self, outputs: &Outputs) -> Fused {
        let bac = outputs.bac(self.primitives);
        self.fuse_with(outputs, bac, &self.resolve(bac))
    }

    /// [`FusionPrimitive::fuse`], given the step's BAC and its resolved weights.
    pub(crate) fn fuse_with(
        &self,
        outputs: &Outputs,
        bac: Bac,
        resolved: &ResolvedWeights,
    ) -> Fused {
        // Over all primitives in canonical order, branch-free: the others have weight 0 and
        // add a zero, which leaves the sum bit for bit as it is (it starts at +0, and in
        // round-to-nearest a sum is −0 only when both terms are).
        // Weights count only relative to each other (the sum is normalised): dividing by the
        // largest keeps the sum finite for huge weights and away from underflow for tiny ones.
        let largest = resolved.weights.iter().fold(0.0f64, |m, &w| m.max(w));
        let scale = if largest > 0.0 { largest } else { 1.0 };
        let mut sum = [0.0, 0.0];
        for (w, v) in resolved.weights.iter().zip(outputs.vectors()) {
            let w = w / scale;
            sum = [sum[0] + w * v[0], sum[1] + w * v[1]];
        }
        Fused {
            vector: normalize(sum),
            bac,
            weights_from: resolved.from,
        }
    }

    /// A key that sorts BACs as their table index does, cheaper to compute: the index reads
    /// the bits of the primitives in use with the first primitive as the most significant,
    /// and so does this key, with the gaps of primitives not in use left as zeros.
    fn table_key(&self, bac: Bac) -> u16 {
        bac.active()
            .intersection(self.primitives)
            .bits()
            .reverse_bits()
    }

    fn find(&self, bac: Bac) -> Option<&Entry> {
        let key = self.table_key(bac);
        let slot = self.table.binary_search_by_key(&key, |e| e.key).ok()?;
        Some(&self.table[slot])
    }

    /// The entries whose weights stand in for an untrusted `bac` (see the module header):
    /// the nearest trusted ones seen longest, all of them when several tie, in table order.
    /// Taking every tied one (their weights averaged) rather than the first in table order
    /// keeps the fallback mirror-symmetric: the table order of a BAC and of its mirror image
    /// differ, so any choice by order would break ties one way on the left and another way on
    /// the right.
    fn neighbours(&self, bac: Bac) -> Vec<&Entry> {
        let unseen = |e: &Entry| u64::MAX - e.weights.seen();
        let trusted = |e: &&Entry| e.weights.seen() >= self.min_steps;
        let key = |e: &Entry| (e.bac.hamming_distance(bac), unseen(e));
        let tied = |key: &dyn Fn(&Entry) -> (u32, u64), pool: &dyn Fn(&&Entry) -> bool| {
            let best = self.table.iter().filter(pool).map(key).min();
            self.table
                .iter()
                .filter(pool)
                .filter(|e| Some(key(e)) == best)
                .collect::<Vec<_>>()
        };
        let nearest = tied(&key, &trusted);
        if nearest.is_empty() {
            tied(&|e: &Entry| (0, unseen(e)), &|_: &&Entry| true)
        } else {
            nearest
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(names: &str) -> PrimitiveSet {
        names.split(',').map(|n| n.parse().unwrap()).collect()
    }

    fn bac(key: &str) -> Bac {
        Bac::parse_key(key).unwrap()
    }

    fn fp() -> FusionPrimitive {
        let mut fp = FusionPrimitive::new(set("ROF,AOS_L,AOS_R,AO_L,AO_R"), 10);
        fp.insert(bac("ROF+AOS_L+AO_L"), vec![0.5, 1.0, 2.0], Some(50))
            .unwrap();
        fp.insert(bac("ROF+AOS_R+AO_R"), vec![0.7, 1.5, 3.0], Some(60))
            .unwrap();
        fp.insert(bac("AOS_L+AOS_R"), vec![2.0, 1.0], Some(5))
            .unwrap();
        fp
    }

    /// Regression: weights near f64::MAX overflowed the sum to infinity (fused to zero,
    /// "go straight"), and subnormal ones lost the direction to rounding.
    #[test]
    fn only_relative_weights_matter_even_at_the_extremes() {
        use robot::{Percept, Scan};
        // A wall 1 m to the left: ROF, AOS_L, AOS_R and AO_L are active.
        let angles: Vec<f64> = (0..181).map(|i| (i as f64 - 90.0).to_radians()).collect();
        let ranges: Vec<f64> = angles
            .iter()
            .map(|a| {
                if *a > 0.0 {
                    (1.0 / a.sin()).min(8.0)
                } else {
                    8.0
                }
            })
            .collect();
        let percept = Percept {
            front: Scan::from_parts(&angles, &ranges, 8.0),
            rear: None,
        };
        let mut evaluator = crate::Evaluator::new(crate::PrimitiveConfig::default());
        let outputs = *evaluator.evaluate(&percept);
        let heading = |scale: f64| {
            let mut fp = FusionPrimitive::new(set("ROF,AOS_L,AOS_R,AO_L,AO_R"), 10);
            let weights = [0.5, 1.0, 0.25, 2.0].map(|w| w * scale).to_vec();
            fp.insert(bac("ROF+AOS_L+AOS_R+AO_L"), weights, None)
                .unwrap();
            fp.fuse(&outputs).vector
        };
        let reference = heading(1.0);
        assert!(reference != [0.0, 0.0]);
        for scale in [1e300, 8e307, 1e-300, 1e-320] {
            let v = heading(scale);
            assert!(
                (v[0] - reference[0]).abs() < 1e-12 && (v[1] - reference[1]).abs() < 1e-12,
                "×{scale}: {v:?} vs {reference:?}"
            );
        }
    }

    #[test]
    fn trusted_bac_uses_its_own_weights() {
        let r = fp().resolve(bac("ROF+AOS_L+AO_L"));
        assert_eq!(r.from, WeightsFrom::Own);
        assert_eq!(r.weights[Primitive::AoL.index()], 2.0);
        assert_eq!(r.weights[Primitive::AoR.index()], 0.0);
    }

    #[test]
    fn unseen_bac_takes_nearest_neighbour_and_mean_weights() {
        // ROF+AOS_L+AO_L+AO_R is 1 away from ROF+AOS_L+AO_L and 3 from the other.
        let r = fp().resolve(bac("ROF+AOS_L+AO_L+AO_R"));
        assert_eq!(r.from, WeightsFrom::Neighbour(bac("ROF+AOS_L+AO_L")));
        assert_eq!(r.weights[Primitive::Rof.index()], 0.5);
        assert_eq!(r.weights[Primitive::AoL.index()], 2.0);
        // AO_R is active in one table BAC only, with weight 3.
        assert_eq!(r.weights[Primitive::AoR.index()], 3.0);
    }

    #[test]
    fn barely_seen_bac_falls_back_and_ties_go_to_the_most_seen() {
        // AOS_L+AOS_R (5 steps) is untrusted; both trusted BACs are 3 away; the second has
        // more steps.
        let r = fp().resolve(bac("AOS_L+AOS_R"));
        assert_eq!(r.from, WeightsFrom::Neighbour(bac("ROF+AOS_R+AO_R")));
        assert_eq!(r.weights[Primitive::AosR.index()], 1.5);
        // AOS_L: mean over the two table BACs where it is active: (1.0 + 2.0) / 2.
        assert_eq!(r.weights[Primitive::AosL.index()], 1.5);
    }

    #[test]
    fn without_trusted_bacs_the_most_seen_serves() {
        let mut fp = FusionPrimitive::new(set("AO_L,AO_R"), 10);
        fp.insert(bac("AO_L"), vec![2.0], Some(3)).unwrap();
        fp.insert(bac("AO_R"), vec![4.0], Some(7)).unwrap();
        let r = fp.resolve(bac("AO_L+AO_R"));
        assert_eq!(r.from, WeightsFrom::Neighbour(bac("AO_R")));
        assert_eq!(r.weights[Primitive::AoL.index()], 2.0);
        assert_eq!(fp.resolve(bac("AO_R")).from, WeightsFrom::Own);
        let empty = FusionPrimitive::new(set("AO_L,AO_R"), 10);
        let r = empty.resolve(bac("AO_L"));
        assert_eq!(r.from, WeightsFrom::Untrained);
        assert_eq!(r.weights[Primitive::AoL.index()], 1.0);
        assert_eq!(empty.resolve(Bac::default()).from, WeightsFrom::Own);
    }

    #[test]
    fn invalid_weights_are_refused() {
        let mut fp = fp();
        assert!(matches!(
            fp.insert(bac("ROT_L"), vec![1.0], None),
            Err(WeightsError::NotInUse {
                primitive: Primitive::RotL,
                ..
            })
        ));
        assert_eq!(
            fp.insert(bac("AO_L"), vec![1.0, 2.0], None),
            Err(WeightsError::WrongCount {
                expected: 1,
                found: 2
            })
        );
        assert!(matches!(
            fp.insert(bac("AO_L"), vec![f64::NAN], None),
            Err(WeightsError::NotFinite { index: 0, .. })
        ));
        assert_eq!(
            fp.insert(bac("ROF+AO_L"), vec![1.0, -0.2], None),
            Err(WeightsError::Negative {
                index: 1,
                value: -0.2
            })
        );
        assert_eq!(
            fp.insert(bac("AOS_L+AOS_R"), vec![1.0, 1.0], None),
            Err(WeightsError::Duplicate(bac("AOS_L+AOS_R")))
        );
    }
}
