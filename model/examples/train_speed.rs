//! Training speed of the fusion model on random patches:
//!   RAYON_NUM_THREADS=2 cargo run --release -p irispath-model --example train_speed -- [BATCH] [PATCH_PX] [STEPS] [VARIANT]
//! Prints seconds per step and samples per second (the first step, which allocates, is left out).

mod common;

use irispath_model::{train::build, ArchOptions, Sample};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    irispath_model::threads::quiet_candle_pool();
    let setup = common::Setup::from_args(4);
    let (batch, px, steps, variant) = (setup.batch, setup.px, setup.count, setup.variant);
    let samples = setup.samples();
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
