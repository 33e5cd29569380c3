//! Inference speed of the model on random patches (the eval-mode forward `costmap` runs):
//!   RAYON_NUM_THREADS=2 cargo run --release -p irispath-model --example infer_speed -- [BATCH] [PATCH_PX] [BATCHES] [VARIANT]
//! Prints seconds per batch and patches per second (the first batch, which allocates, is left out).

mod common;

use irispath_model::{train::build, ArchOptions, Sample};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    irispath_model::threads::quiet_candle_pool();
    let setup = common::Setup::from_args(8);
    let (batch, px, batches, variant) = (setup.batch, setup.px, setup.count, setup.variant);
    let samples = setup.samples();
    let arch = ArchOptions {
        variant,
        patch_px: px,
        ..ArchOptions::default()
    };
    let (net, _params) = build(&arch, &samples, None)?;
    let refs: Vec<&Sample> = samples.iter().collect();
    let (mut total, mut cpu) = (0.0, 0.0);
    for s in 0..=batches {
        let t0 = std::time::Instant::now();
        let c0 = irispath_model::threads::process_cpu_seconds();
        let b = irispath_model::sample::batch(&refs, &net.config.normalisation, px)?;
        let y = net.forward(&b.rgb, &b.ir, &b.speed)?;
        let first = y.flatten_all()?.to_vec1::<f32>()?[0];
        let dt = t0.elapsed().as_secs_f64();
        if s > 0 {
            total += dt;
            cpu += irispath_model::threads::process_cpu_seconds() - c0;
        }
        println!("batch {s}: first cost {first:.4}, {dt:.3} s");
    }
    let per = total / batches.max(1) as f64;
    let cpu_per = cpu / batches.max(1) as f64;
    println!(
        "{} batch {batch}, {px} px, {} threads: {per:.3} s/batch, {:.1} patches/s; {cpu_per:.3} CPU s/batch, {:.1} patches per CPU s",
        variant.name(),
        candle_core::utils::get_num_threads(),
        batch as f64 / per,
        batch as f64 / cpu_per
    );
    Ok(())
}
