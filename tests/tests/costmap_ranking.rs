//! The costmap ranks the synthetic world's terrain classes in their true vibration order, and at
//! night the IR and fusion variants keep the ranking while RGB-only degrades (issue 10's judge
//! on the project's synthetic world; `irispath_e2e::ranking`). One world (40 s day and night
//! runs, the night RGB dark), one seed, each variant trained on both runs; Kendall's tau of the
//! class means on one-class patches, +1 the true order, in steps of 0.2 (one swapped pair of
//! the five classes). Measured with these settings (seed 3): IR +0.6 by day, +0.6 at night;
//! fusion +0.8, +0.6; RGB +0.8, +0.2. The bounds leave one swapped pair of margin. The
//! training is deterministic for a seed and thread count, so this is no coin toss in CI; the
//! spread of seeds is in BENCHMARKS.md (`examples/costmap_ranking` with several seeds).

use irispath_e2e::ranking::{Settings, World};
use irispath_model::Variant;

#[test]
fn ir_and_fusion_keep_the_ranking_at_night_while_rgb_degrades() {
    let world = World::new(&Settings {
        epochs: 12,
        ..Settings::default()
    });
    let [ir_day, ir_night] = world.judge(Variant::Ir, 3);
    let [rgb_day, rgb_night] = world.judge(Variant::Rgb, 3);
    let [fusion_day, fusion_night] = world.judge(Variant::Fusion, 3);
    // By day every variant sees the terrain: each ranks the classes mostly right.
    for (name, j) in [("ir", ir_day), ("rgb", rgb_day), ("fusion", fusion_day)] {
        assert!(j.tau >= 0.4, "{name} by day: tau {:+.2}", j.tau);
    }
    // At night the thermal image still shows it.
    for (name, j) in [("ir", ir_night), ("fusion", fusion_night)] {
        assert!(j.tau >= 0.4, "{name} at night: tau {:+.2}", j.tau);
    }
    // The dark RGB frame does not: RGB-only loses at least two pairs of its day order and
    // ranks below both variants that read the IR.
    assert!(
        rgb_day.tau - rgb_night.tau >= 0.4,
        "rgb by day {:+.2}, at night {:+.2}",
        rgb_day.tau,
        rgb_night.tau
    );
    assert!(
        rgb_night.tau < ir_night.tau.min(fusion_night.tau),
        "rgb at night {:+.2} against ir {:+.2} and fusion {:+.2}",
        rgb_night.tau,
        ir_night.tau,
        fusion_night.tau
    );
}
