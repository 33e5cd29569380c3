//! Speed of each convolution shape of a ResNet-18 encoder at 64 px (the eval-mode forward with
//! a folded bias and ReLU, as `costmap` runs it), on random inputs:
//!   RAYON_NUM_THREADS=2 cargo run --release -p irispath-model --example conv_speed -- [BATCH 64] [REPS 10]
//! Prints milliseconds per call (the fastest of REPS after one warm-up) and GFLOP/s counted as the direct
//! convolution's multiply-adds (so a Winograd convolution shows its gain as a higher rate).

use candle_core::{Device, Tensor};
use irispath_model::conv::Conv2d;
use irispath_model::fold::ChannelAffine;
use irispath_model::params::Params;
fn main() {
    irispath_model::threads::quiet_candle_pool();
    let b: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(64);
    let reps: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let mut p = Params::seeded(1);
    // (name, cin, cout, k, s, pad, input hw)
    let layers = [
        ("stem", 3, 64, 7, 2, 3, 64),
        ("l1 s1", 64, 64, 3, 1, 1, 16),
        ("l2 s2", 64, 128, 3, 2, 1, 16),
        ("l2 s1", 128, 128, 3, 1, 1, 8),
        ("l3 s2", 128, 256, 3, 2, 1, 8),
        ("l3 s1", 256, 256, 3, 1, 1, 4),
        ("l4 s2", 256, 512, 3, 2, 1, 4),
        ("l4 s1", 512, 512, 3, 1, 1, 2),
        ("ds l2", 64, 128, 1, 2, 0, 16),
    ];
    let mut total = 0.0;
    for (i, (name, cin, cout, k, s, pad, hw)) in layers.into_iter().enumerate() {
        let c = Conv2d::new(&mut p, &format!("c{i}"), cin, cout, k, s, pad).unwrap();
        let x = Tensor::randn(0f32, 1.0, (b, hw, hw, cin), &Device::Cpu).unwrap();
        let affine = std::sync::Arc::new(ChannelAffine {
            scale: vec![0.9f32; cout],
            shift: vec![0.1f32; cout],
        });
        let t = c.prepare(&c.weight).unwrap();
        let _ = c.forward_folded(&x, &affine, true, t.clone()).unwrap();
        // The fastest of `reps` calls: on a shared machine the mean mostly measures the others.
        let mut dt = f64::INFINITY;
        for _ in 0..reps {
            let t0 = std::time::Instant::now();
            let _ = c.forward_folded(&x, &affine, true, t.clone()).unwrap();
            dt = dt.min(t0.elapsed().as_secs_f64());
        }
        let ho = (hw + 2 * pad - k) / s + 1;
        let flop = 2.0 * (b * ho * ho * cout * cin * k * k) as f64;
        total += dt;
        println!(
            "{name:6} {:7.2} ms  {:6.1} GFLOP/s (direct-equivalent)",
            dt * 1e3,
            flop / dt / 1e9
        );
    }
    println!("total {:.1} ms", total * 1e3);
}
