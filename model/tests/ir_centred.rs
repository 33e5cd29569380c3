//! `ir_centred`: a model that takes each IR patch's mean off sees the same patch whatever its
//! absolute level (a night's colder ground, the camera's drift), and one that does not, does
//! not; its normalisation is of the centred patches.

mod common;

use common::samples;
use irispath_model::train::build;
use irispath_model::{ArchOptions, Sample, Variant};

/// The costs of `data`, and of `data` with every IR count raised by `offset`.
fn costs_and_shifted(centred: bool, data: &[Sample], offset: f32) -> (Vec<f32>, Vec<f32>) {
    let px = 32;
    let arch = ArchOptions {
        variant: Variant::Ir,
        patch_px: px,
        encoder_width: 8,
        fourier_m: 4,
        ir_centred: centred,
        ..ArchOptions::default()
    };
    let (net, _params) = build(&arch, data, None).expect("model");
    assert_eq!(net.config.ir_centred, centred);
    let shifted: Vec<Sample> = data
        .iter()
        .map(|s| Sample {
            ir: s.ir.iter().map(|v| v + offset).collect(),
            ..s.clone()
        })
        .collect();
    let run = |d: &[Sample]| irispath_model::costmap::infer(&net, d).expect("infer");
    (run(data), run(&shifted))
}

#[test]
fn a_centred_model_ignores_the_ir_level_and_a_plain_one_does_not() {
    let data = samples(6, 32, 11);
    let (a, b) = costs_and_shifted(true, &data, 150.0);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max);
    assert!(worst <= 1e-4, "centred: costs moved by {worst}");
    let (a, b) = costs_and_shifted(false, &data, 150.0);
    let moved = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max);
    assert!(moved > 1e-3, "plain: costs moved by only {moved}");
}

#[test]
fn the_centred_normalisation_is_of_the_patches_less_their_means() {
    let px = 32;
    let data = samples(4, px, 11);
    let n = irispath_model::sample::normalisation_of(&data, true);
    assert_eq!(n.ir_mean, 0.0);
    // Uniform counts over 1000..2000: a standard deviation of 1000 / sqrt(12) about each mean.
    assert!((n.ir_std - 288.7).abs() < 15.0, "{}", n.ir_std);
    let plain = irispath_model::sample::normalisation_of(&data, false);
    assert!((plain.ir_mean - 1500.0).abs() < 15.0, "{}", plain.ir_mean);
}
