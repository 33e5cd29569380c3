//! What the speed examples share: their arguments and random patches.

use irispath_model::{Sample, Variant};
use rand::{Rng, SeedableRng};

/// `[BATCH] [PATCH_PX] [COUNT] [VARIANT]` from the command line.
pub struct Setup {
    pub batch: usize,
    pub px: usize,
    /// Steps or batches to time.
    pub count: usize,
    pub variant: Variant,
}

impl Setup {
    pub fn from_args(default_count: usize) -> Setup {
        let args: Vec<String> = std::env::args().collect();
        let number =
            |k: usize, default: usize| args.get(k).and_then(|s| s.parse().ok()).unwrap_or(default);
        Setup {
            batch: number(1, 16),
            px: number(2, 64),
            count: number(3, default_count),
            variant: match args.get(4).map(String::as_str) {
                Some("rgb") => Variant::Rgb,
                Some("ir") => Variant::Ir,
                _ => Variant::Fusion,
            },
        }
    }

    /// `batch` patches of random RGB (0..255), IR counts (20000..30000), speeds and costs.
    pub fn samples(&self) -> Vec<Sample> {
        let (px, mut rng) = (self.px, rand_chacha::ChaCha8Rng::seed_from_u64(1));
        (0..self.batch)
            .map(|i| Sample {
                rgb: (0..3 * px * px)
                    .map(|_| rng.random_range(0.0..255.0))
                    .collect(),
                ir: (0..px * px)
                    .map(|_| rng.random_range(20000.0..30000.0))
                    .collect(),
                speed_mps: rng.random_range(0.0..2.0),
                cost: rng.random_range(0.0..1.0),
                stamp_ns: i as i64,
            })
            .collect()
    }
}
