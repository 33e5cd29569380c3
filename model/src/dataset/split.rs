//! The validation split: whole time blocks of each run, drawn with the seed; a label window
//! that reaches into a block of the other split is left out, so no window is on both sides.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, BTreeSet};

/// Options of the split.
#[derive(Clone, Debug)]
pub struct SplitOptions {
    /// Length of a block, seconds.
    pub block_s: f64,
    /// Share of the blocks that validate.
    pub val_fraction: f64,
    pub seed: u64,
}

impl Default for SplitOptions {
    fn default() -> Self {
        SplitOptions {
            block_s: 5.0,
            val_fraction: 0.2,
            seed: 0,
        }
    }
}

/// Where each item went.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Side {
    Train,
    Val,
    /// Its window spans blocks of both sides.
    LeftOut,
}

/// Sides of items given as (run, window start, window end).
pub fn split(items: &[(String, i64, i64)], o: &SplitOptions) -> Vec<Side> {
    let block_ns = ((o.block_s * 1e9) as i64).max(1);
    let mut t0: BTreeMap<&str, i64> = BTreeMap::new();
    for (run, s, _) in items {
        let e = t0.entry(run.as_str()).or_insert(*s);
        *e = (*e).min(*s);
    }
    let block = |run: &str, t: i64| (run.to_string(), (t - t0[run]).div_euclid(block_ns));
    let blocks: BTreeSet<(String, i64)> = items
        .iter()
        .flat_map(|(r, s, e)| [block(r, *s), block(r, *e)])
        .collect();
    let mut order: Vec<&(String, i64)> = blocks.iter().collect();
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed ^ 0x5350_4c49_5421);
    for i in (1..order.len()).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
    let n_val = if order.len() < 2 {
        0
    } else {
        ((order.len() as f64 * o.val_fraction).round() as usize).clamp(1, order.len() - 1)
    };
    let val: BTreeSet<&(String, i64)> = order.into_iter().take(n_val).collect();
    items
        .iter()
        .map(|(r, s, e)| {
            let (a, b) = (val.contains(&block(r, *s)), val.contains(&block(r, *e)));
            match (a, b) {
                (true, true) => Side::Val,
                (false, false) => Side::Train,
                _ => Side::LeftOut,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_go_whole_to_one_side_and_straddling_windows_are_left_out() {
        let s = 1_000_000_000i64;
        // Windows of 1 s every 0.5 s over 40 s.
        let items: Vec<(String, i64, i64)> = (0..80)
            .map(|i| ("r".to_string(), i * s / 2, i * s / 2 + s))
            .collect();
        let o = SplitOptions {
            block_s: 5.0,
            val_fraction: 0.25,
            seed: 3,
        };
        let sides = split(&items, &o);
        let val = sides.iter().filter(|x| **x == Side::Val).count();
        let train = sides.iter().filter(|x| **x == Side::Train).count();
        assert!(val > 0 && train > val, "{val} {train}");
        // Within a block every kept window is on one side.
        for b in 0..8 {
            let inside: BTreeSet<Side> = items
                .iter()
                .zip(&sides)
                .filter(|((_, st, e), _)| {
                    st / (5 * s) == b && e / (5 * s) == b && (e % (5 * s)) != 0
                })
                .map(|(_, side)| *side)
                .collect();
            assert!(inside.len() <= 1, "block {b}: {inside:?}");
        }
        // The same seed gives the same split; another seed another.
        assert_eq!(split(&items, &o), sides);
        let other: Vec<Vec<Side>> = (4..10)
            .map(|seed| split(&items, &SplitOptions { seed, ..o.clone() }))
            .collect();
        assert!(other.iter().any(|x| *x != sides));
    }
}
