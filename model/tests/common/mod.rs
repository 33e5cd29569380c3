//! What the model's tests share: random patches.

use irispath_model::Sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` patches of `px` with random RGB (0..255), IR counts (1000..2000), speeds and costs.
pub fn samples(n: usize, px: usize, seed: u64) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| Sample {
            rgb: (0..3 * px * px)
                .map(|_| rng.random_range(0.0..255.0))
                .collect(),
            ir: (0..px * px)
                .map(|_| rng.random_range(1000.0..2000.0))
                .collect(),
            speed_mps: rng.random_range(0.2..2.0),
            cost: rng.random_range(0.0..3.0),
            stamp_ns: i as i64,
        })
        .collect()
}
