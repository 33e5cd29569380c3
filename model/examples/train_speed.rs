//! Training speed of the fusion model on random patches:
//!   RAYON_NUM_THREADS=2 cargo run --release -p irispath-model --example train_speed -- [BATCH] [PATCH_PX] [STEPS] [VARIANT]
//! Prints seconds per step and samples per second (the first step, which allocates, is left out).

use irispath_model::{train::build, ArchOptions, Sample, Variant};
use rand::{Rng, SeedableRng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    irispath_model::threads::quiet_candle_pool();
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(16);
    let px: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(64);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(4);
    let variant = match args.get(4).map(String::as_str) {
        Some("rgb") => Variant::Rgb,
        Some("ir") => Variant::Ir,
        _ => Variant::Fusion,
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let samples: Vec<Sample> = (0..batch)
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
        .collect();
    let arch = ArchOptions {
        variant,
        patch_px: px,
        ..ArchOptions::default()
    };
    let (net, params) = build(&arch, &samples, None)?;
    let mut opt = irispath_model::adamw::AdamW::new(params.trainable(), Default::default());
    let refs: Vec<&Sample> = samples.iter().collect();
    let (mut total, mut cpu) = (0.0, 0.0);
    for s in 0..=steps {
        let t0 = std::time::Instant::now();
        let c0 = irispath_model::threads::process_cpu_seconds();
        let b = irispath_model::sample::batch(&refs, &net.config.normalisation, px)?;
        let y = net.forward_normalised(&b.rgb, &b.ir, &b.speed, true)?;
        let l = (y - &b.target)?.sqr()?.mean_all()?;
        let tf = t0.elapsed().as_secs_f64();
        let grads = l.backward()?;
        let tb = t0.elapsed().as_secs_f64();
        opt.step(&grads)?;
        let loss = l.to_scalar::<f32>()?;
        let dt = t0.elapsed().as_secs_f64();
        println!(
            "  forward {tf:.3} s, backward {:.3} s, optimiser {:.3} s",
            tb - tf,
            dt - tb
        );
        if s > 0 {
            total += dt;
            cpu += irispath_model::threads::process_cpu_seconds() - c0;
        }
        println!("step {s}: loss {loss:.4}, {dt:.3} s");
    }
    let per = total / steps.max(1) as f64;
    let cpu_per = cpu / steps.max(1) as f64;
    println!(
        "{} batch {batch}, {px} px, {} threads: {per:.3} s/step, {:.1} samples/s; {cpu_per:.3} CPU s/step, {:.1} samples per CPU s",
        variant.name(),
        candle_core::utils::get_num_threads(),
        batch as f64 / per,
        batch as f64 / cpu_per
    );
    Ok(())
}
