//! The costmap's ranking of the terrain classes (`irispath_e2e::ranking`), with any settings
//! and several seeds:
//!
//!   cargo run --release -p irispath-e2e --example costmap_ranking -- [EPOCHS 6] [ENCODER_WIDTH 16] [SECONDS 40] [LR 0.002] [IR_CENTRED 1|0] [VARIANTS ir,rgb,fusion] [SEEDS 3]
//!
//! With several seeds (`3,4,5`: each the weights', the Fourier matrix's, the shuffling's and the
//! split's), each variant is trained once per seed and the mean tau per variant and condition
//! is printed last: a single training on this little data swings tau by +-0.4.

use irispath_e2e::ranking::{Settings, World};
use irispath_model::Variant;

/// The `k`th command-line argument, or `default`.
fn arg<T: std::str::FromStr>(k: usize, default: T) -> T {
    std::env::args()
        .nth(k)
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let settings = Settings {
        epochs: arg(1, 6),
        encoder_width: arg(2, 16),
        seconds: arg(3, 40.0),
        lr: arg(4, 2e-3),
        ir_centred: arg(5, 1u8) == 1,
    };
    let t0 = std::time::Instant::now();
    let world = World::new(&settings);
    println!(
        "day and night runs, pairs and labels: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let variants: String = arg(6, "ir,rgb,fusion".to_string());
    let seeds: Vec<u64> = arg(7, "3".to_string())
        .split(',')
        .filter_map(|s| s.parse().ok())
        .collect();
    let mut means = Vec::new();
    for v in [Variant::Ir, Variant::Rgb, Variant::Fusion] {
        if !variants.split(',').any(|n| n == v.name()) {
            continue;
        }
        let taus: Vec<[f64; 2]> = seeds
            .iter()
            .map(|&s| world.judge(v, s).map(|j| j.tau))
            .collect();
        let mean = |k: usize| taus.iter().map(|t| t[k]).sum::<f64>() / taus.len().max(1) as f64;
        means.push((v, mean(0), mean(1)));
    }
    println!("mean tau over seeds {seeds:?}:");
    for (v, day, night) in means {
        println!("  {:6} day {day:+.2} night {night:+.2}", v.name());
    }
}
