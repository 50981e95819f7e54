//! What the sweep's results say, counted as the paper counted (SPEC §9).
//!
//! Every function reads a list of [`ControllerResult`]s (one demonstration's, unless said
//! otherwise) and computes; nothing here runs a simulation.

use crate::sweep::{ControllerResult, results_of, subset_name};
use behaviors::PrimitiveType;
use rand::{Rng, RngExt};
use serde::Serialize;
use std::collections::HashMap;

/// Success by subset mask, for one demonstration.
#[derive(Debug, Clone)]
pub struct Outcomes {
    success: HashMap<u8, bool>,
}

impl Outcomes {
    /// The outcomes of `demo` among `results`.
    pub fn of(results: &[ControllerResult], demo: &str) -> Outcomes {
        Outcomes {
            success: results_of(results, demo)
                .map(|r| (r.bits, r.success))
                .collect(),
        }
    }

    /// Whether subset `bits` succeeded; `None` if it was not swept.
    pub fn get(&self, bits: u8) -> Option<bool> {
        self.success.get(&bits).copied()
    }

    /// The subsets swept.
    pub fn len(&self) -> usize {
        self.success.len()
    }

    /// Whether nothing was swept.
    pub fn is_empty(&self) -> bool {
        self.success.is_empty()
    }

    /// The successful subsets, smallest first, then by mask.
    pub fn successes(&self) -> Vec<u8> {
        let mut s: Vec<u8> = self
            .success
            .iter()
            .filter(|(_, ok)| **ok)
            .map(|(b, _)| *b)
            .collect();
        s.sort_by_key(|b| (b.count_ones(), *b));
        s
    }

    /// The successful subsets of exactly `size` types.
    pub fn successes_of_size(&self, size: u32) -> Vec<u8> {
        self.successes()
            .into_iter()
            .filter(|b| b.count_ones() == size)
            .collect()
    }
}

/// The paper's Table I and the count beside it.
#[derive(Debug, Clone, Serialize)]
pub struct TableOne {
    /// Successful two-type subsets.
    pub pairs: Vec<String>,
    /// Successful three-type subsets.
    pub triples: Vec<String>,
    /// Successful subsets of four or more types that contain no Table I subset (as the paper
    /// counted "14 others").
    pub four_or_more_minimal: usize,
    /// All successful subsets of four or more types.
    pub four_or_more_total: usize,
    /// Whether the full set succeeded (the paper counted it among its 14, though it contains
    /// Table I subsets).
    pub full_set: bool,
}

/// Table I of one demonstration's outcomes.
pub fn table_one(o: &Outcomes) -> TableOne {
    let pairs = o.successes_of_size(2);
    let triples = o.successes_of_size(3);
    let listed: Vec<u8> = pairs.iter().chain(&triples).copied().collect();
    let big: Vec<u8> = o
        .successes()
        .into_iter()
        .filter(|b| b.count_ones() >= 4)
        .collect();
    let minimal = big
        .iter()
        .filter(|&&b| listed.iter().all(|&t| b & t != t))
        .count();
    TableOne {
        pairs: pairs.into_iter().map(subset_name).collect(),
        triples: triples.into_iter().map(subset_name).collect(),
        four_or_more_minimal: minimal,
        four_or_more_total: big.len(),
        full_set: o.get(255) == Some(true),
    }
}

/// How well another demonstration's outcomes agree with the reference's, subset by subset.
#[derive(Debug, Clone, Serialize)]
pub struct Agreement {
    /// The other demonstration.
    pub demo: String,
    /// Agreeing subsets and their number on the paper's sampling: the reference's successes
    /// plus as many of its failures drawn at random.
    pub sampled: (usize, usize),
    /// Agreeing subsets and their number over every subset swept in both.
    pub all: (usize, usize),
    /// Cohen's kappa over every subset; `None` when chance agreement is total.
    pub kappa: Option<f64>,
}

/// Agreement of `other` with `reference`; the paper's random sample of failures is drawn
/// from `rng`.
pub fn agreement(
    reference: &Outcomes,
    other: &Outcomes,
    other_name: &str,
    rng: &mut impl Rng,
) -> Agreement {
    let mut both: Vec<(u8, bool, bool)> = reference
        .success
        .iter()
        .filter_map(|(&b, &r)| other.get(b).map(|o| (b, r, o)))
        .collect();
    both.sort_by_key(|t| t.0);
    let agree = |set: &[(u8, bool, bool)]| set.iter().filter(|t| t.1 == t.2).count();
    let successes: Vec<_> = both.iter().copied().filter(|t| t.1).collect();
    let mut failures: Vec<_> = both.iter().copied().filter(|t| !t.1).collect();
    // A partial Fisher–Yates shuffle: the first |successes| failures are the sample.
    let take = successes.len().min(failures.len());
    for i in 0..take {
        let j = rng.random_range(i..failures.len());
        failures.swap(i, j);
    }
    let sampled: Vec<_> = successes.iter().chain(&failures[..take]).copied().collect();
    let n = both.len() as f64;
    let p_ref = both.iter().filter(|t| t.1).count() as f64 / n;
    let p_other = both.iter().filter(|t| t.2).count() as f64 / n;
    let observed = agree(&both) as f64 / n;
    let chance = p_ref * p_other + (1.0 - p_ref) * (1.0 - p_other);
    Agreement {
        demo: other_name.to_string(),
        sampled: (agree(&sampled), sampled.len()),
        all: (agree(&both), both.len()),
        kappa: (chance < 1.0 && n > 0.0).then(|| (observed - chance) / (1.0 - chance)),
    }
}

/// A type whose presence never changed success once some others were in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Indifference {
    /// The type.
    pub kind: String,
    /// The types that, once in, make it indifferent.
    pub given: Vec<String>,
    /// Subset pairs (without / with the type) compared.
    pub pairs: usize,
}

/// How often adding `kind` to a subset holding `given` left success unchanged: (unchanged,
/// compared).
pub fn unchanged_by(o: &Outcomes, kind: PrimitiveType, given: &[PrimitiveType]) -> (usize, usize) {
    let bit =
        |t: PrimitiveType| 1u8 << PrimitiveType::ALL.iter().position(|&a| a == t).unwrap_or(0);
    let k = bit(kind);
    let g = given.iter().fold(0u8, |m, &t| m | bit(t));
    let (mut same, mut pairs) = (0, 0);
    for s in 1..=255u8 {
        if s & g != g || s & k != 0 {
            continue;
        }
        if let (Some(a), Some(b)) = (o.get(s), o.get(s | k)) {
            pairs += 1;
            same += usize::from(a == b);
        }
    }
    (same, pairs)
}

/// Subset pairs a context must have been tested on before a type counts as indifferent in
/// it (a partial sweep tests some contexts on one or two pairs only).
pub const MIN_PAIRS: usize = 8;

/// Every type that is indifferent given a pair of other types (or given one), with no
/// smaller context already making it so, tested on at least [`MIN_PAIRS`] subset pairs.
pub fn indifferences(o: &Outcomes) -> Vec<Indifference> {
    let types = PrimitiveType::ALL;
    let mut found = Vec::new();
    for &kind in &types {
        let others: Vec<PrimitiveType> = types.iter().copied().filter(|&t| t != kind).collect();
        let mut singles = Vec::new();
        for &a in &others {
            let (same, pairs) = unchanged_by(o, kind, &[a]);
            if pairs >= MIN_PAIRS && same == pairs {
                singles.push(a);
                found.push(Indifference {
                    kind: kind.name().to_string(),
                    given: vec![a.name().to_string()],
                    pairs,
                });
            }
        }
        for (i, &a) in others.iter().enumerate() {
            for &b in &others[i + 1..] {
                if singles.contains(&a) || singles.contains(&b) {
                    continue;
                }
                let (same, pairs) = unchanged_by(o, kind, &[a, b]);
                if pairs >= MIN_PAIRS && same == pairs {
                    found.push(Indifference {
                        kind: kind.name().to_string(),
                        given: vec![a.name().to_string(), b.name().to_string()],
                        pairs,
                    });
                }
            }
        }
    }
    found
}

/// Mean full-lap wall distances of a demonstration's successful controllers, metres.
#[derive(Debug, Clone, Serialize)]
pub struct WallMeans {
    /// Controllers whose lap closed.
    pub laps: usize,
    /// Mean left wall distance, every reading kept (the paper's MLW).
    pub mlw_m: Option<f64>,
    /// Mean right wall distance, every reading kept (the paper's MRW).
    pub mrw_m: Option<f64>,
    /// The same without junction openings.
    pub mlw_filtered_m: Option<f64>,
    /// The same without junction openings.
    pub mrw_filtered_m: Option<f64>,
}

/// The wall means over the closed laps of `demo`'s successful controllers.
pub fn wall_means(results: &[ControllerResult], demo: &str) -> WallMeans {
    let laps: Vec<_> = results_of(results, demo)
        .filter_map(|r| r.lap.as_ref())
        .filter(|l| l.closed)
        .collect();
    let mean = |f: &dyn Fn(&crate::sweep::LapResult) -> Option<f64>| {
        let v: Vec<f64> = laps.iter().filter_map(|l| f(l)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    WallMeans {
        laps: laps.len(),
        mlw_m: mean(&|l| l.mlw_m),
        mrw_m: mean(&|l| l.mrw_m),
        mlw_filtered_m: mean(&|l| l.mlw_filtered_m),
        mrw_filtered_m: mean(&|l| l.mrw_filtered_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn outcomes(success: impl Fn(u8) -> bool) -> Outcomes {
        Outcomes {
            success: (1..=255u8).map(|b| (b, success(b))).collect(),
        }
    }

    const ROF: u8 = 1;
    const ROR: u8 = 2;
    const AOS: u8 = 4;
    const AO: u8 = 8;

    #[test]
    fn table_one_lists_pairs_and_triples_and_counts_bigger_sets_both_ways() {
        // Success: exactly the supersets of {AOS, AO}, and {ROF, ROR, x, y} for any x, y.
        let o = outcomes(|b| b & (AOS | AO) == AOS | AO);
        let t = table_one(&o);
        assert_eq!(t.pairs, ["AOS,AO"]);
        assert_eq!(t.triples.len(), 6, "{t:?}");
        // Every bigger success contains the pair: none is minimal.
        assert_eq!(t.four_or_more_minimal, 0);
        assert_eq!(t.four_or_more_total, 64 - 1 - 6);
        assert!(t.full_set);
    }

    const ROT: u8 = 16;
    const RONT: u8 = 32;

    #[test]
    fn a_four_type_success_outside_every_table_one_subset_counts_once() {
        // The supersets of {AOS, AO}, and one four-type set that holds neither pair member
        // together: exactly one minimal four-or-more success.
        let four = ROF | ROR | ROT | RONT;
        let o = outcomes(|b| b & (AOS | AO) == AOS | AO || b == four);
        let t = table_one(&o);
        assert_eq!(t.pairs, ["AOS,AO"]);
        assert_eq!(t.four_or_more_minimal, 1, "{t:?}");
        assert_eq!(t.four_or_more_total, 64 - 1 - 6 + 1);
        // Supersets of a four-type success are counted too, as long as they hold no Table I
        // subset: the four-type set and its 15 supersets.
        let t = table_one(&outcomes(|b| b & four == four));
        assert!(t.pairs.is_empty() && t.triples.is_empty());
        assert_eq!(t.four_or_more_minimal, 16, "{t:?}");
        // A triple holding two of the four types does not remove the four-type set: only a
        // Table I subset *inside* it does.
        let t = table_one(&outcomes(|b| b == four || b == ROF | ROR | AOS));
        assert_eq!(t.four_or_more_minimal, 1, "{t:?}");
        let t = table_one(&outcomes(|b| b == four || b == ROF | ROR | ROT));
        assert_eq!(t.four_or_more_minimal, 0, "{t:?}");
    }

    #[test]
    fn identical_outcomes_agree_fully_and_opposite_ones_not_at_all() {
        let a = outcomes(|b| b & AOS != 0);
        let not_a = outcomes(|b| b & AOS == 0);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let same = agreement(&a, &a, "a", &mut rng);
        assert_eq!(same.all, (255, 255));
        assert_eq!(
            same.sampled,
            (255, 255),
            "128 successes and all 127 failures"
        );
        assert!((same.kappa.unwrap() - 1.0).abs() < 1e-12);
        let opposite = agreement(&a, &not_a, "not a", &mut rng);
        assert_eq!(opposite.all.0, 0);
        assert!(opposite.kappa.unwrap() < -0.99);
    }

    #[test]
    fn kappa_is_near_zero_for_unrelated_outcomes() {
        let a = outcomes(|b| b & ROF != 0);
        let b = outcomes(|b| b & ROR != 0);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let k = agreement(&a, &b, "b", &mut rng).kappa.unwrap();
        assert!(k.abs() < 0.05, "{k}");
    }

    #[test]
    fn a_type_that_never_matters_is_found_indifferent_from_the_empty_context_up() {
        // Success depends on AOS alone: every other type is indifferent given anything.
        let o = outcomes(|b| b & AOS != 0);
        let (same, pairs) = unchanged_by(&o, PrimitiveType::Ror, &[PrimitiveType::Rot]);
        assert_eq!((same, pairs), (pairs, 64));
        let found = indifferences(&o);
        assert!(found.iter().all(|f| f.kind != "AOS"), "{found:?}");
        assert!(found.iter().any(|f| f.kind == "ROR" && f.given.len() == 1));
    }
}
