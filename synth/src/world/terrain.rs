//! Terrain classes and their physical properties.

use serde::{Deserialize, Serialize};

/// Index of a terrain class in [`super::World::classes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TerrainClassId(pub u8);

/// Number of detail-noise octaves every class texture is built from (wavelengths 2.26 m,
/// 1.01 m, 0.41 m, 0.24 m, 0.11 m, 6.3 cm, 3.3 cm, 1.6 cm).
pub const DETAIL_OCTAVES: usize = 8;

/// One terrain class: its look in RGB and thermal, its LiDAR reflectivity and how hard it
/// shakes the robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TerrainClass {
    /// Index of this class.
    pub id: TerrainClassId,
    /// Name, e.g. `"grass"`.
    pub name: String,
    /// Base RGB colour (display values in 0..1 at day exposure 1).
    pub rgb: [f32; 3],
    /// Second colour the tint noise blends towards (dry grass, wet soil, ...).
    pub rgb_alt: [f32; 3],
    /// Relative brightness modulation per unit of detail noise (colour *= 1 + contrast * detail;
    /// the detail noise has about unit RMS).
    pub contrast: f32,
    /// Weight of each detail octave (coarsest first): the texture's spectrum.
    pub octave_weights: [f32; DETAIL_OCTAVES],
    /// Mean surface temperature in the day run, degrees Celsius.
    pub temperature_day_c: f32,
    /// Mean surface temperature in the night run, degrees Celsius.
    pub temperature_night_c: f32,
    /// Temperature swing of the texture, kelvin per unit of detail noise.
    pub temperature_texture_k: f32,
    /// Mean LiDAR reflectivity, 0..255.
    pub reflectivity: f32,
    /// Reflectivity swing of the texture per unit of detail noise.
    pub reflectivity_texture: f32,
    /// RMS of the vertical acceleration the class causes at the reference speed, m/s^2.
    pub vibration_rms: f64,
}

/// The five classes of the synthetic IISc off-road area, in increasing vibration order.
pub fn standard_classes() -> Vec<TerrainClass> {
    let class = |id: u8,
                 name: &str,
                 rgb: [f32; 3],
                 rgb_alt: [f32; 3],
                 contrast: f32,
                 octave_weights: [f32; DETAIL_OCTAVES],
                 temps: (f32, f32, f32),
                 refl: (f32, f32),
                 vibration_rms: f64| TerrainClass {
        id: TerrainClassId(id),
        name: name.to_owned(),
        rgb,
        rgb_alt,
        contrast,
        octave_weights,
        temperature_day_c: temps.0,
        temperature_night_c: temps.1,
        temperature_texture_k: temps.2,
        reflectivity: refl.0,
        reflectivity_texture: refl.1,
        vibration_rms,
    };
    vec![
        class(
            0,
            "dirt_path",
            [0.60, 0.45, 0.32],
            [0.66, 0.55, 0.40],
            0.18,
            [0.60, 0.50, 0.45, 0.35, 0.30, 0.25, 0.20, 0.15],
            (38.0, 23.5, 1.5),
            (95.0, 18.0),
            0.35,
        ),
        class(
            1,
            "grass",
            [0.26, 0.44, 0.15],
            [0.52, 0.54, 0.24],
            0.25,
            [0.30, 0.30, 0.35, 0.40, 0.50, 0.60, 0.60, 0.55],
            (29.0, 15.5, 1.0),
            (160.0, 30.0),
            0.90,
        ),
        class(
            2,
            "gravel",
            [0.56, 0.54, 0.50],
            [0.46, 0.41, 0.37],
            0.28,
            [0.20, 0.20, 0.25, 0.30, 0.45, 0.65, 0.80, 0.70],
            (42.0, 21.0, 2.0),
            (120.0, 35.0),
            1.70,
        ),
        class(
            3,
            "tree_roots",
            [0.32, 0.23, 0.16],
            [0.45, 0.38, 0.24],
            0.32,
            [0.35, 0.55, 0.70, 0.60, 0.40, 0.30, 0.20, 0.15],
            (31.5, 18.5, 2.5),
            (70.0, 30.0),
            2.80,
        ),
        class(
            4,
            "rocks",
            [0.52, 0.50, 0.48],
            [0.35, 0.33, 0.32],
            0.36,
            [0.45, 0.65, 0.80, 0.60, 0.35, 0.25, 0.20, 0.15],
            (46.0, 26.5, 3.0),
            (55.0, 25.0),
            4.50,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_are_physically_distinct() {
        let classes = standard_classes();
        assert!(classes.len() >= 5);
        for (i, c) in classes.iter().enumerate() {
            assert_eq!(usize::from(c.id.0), i);
            assert!((0.0..=255.0).contains(&c.reflectivity));
        }
        for pair in classes.windows(2) {
            assert!(pair[1].vibration_rms > pair[0].vibration_rms);
        }
        let by_name = |n: &str| {
            classes
                .iter()
                .find(|c| c.name == n)
                .map(|c| c.temperature_night_c)
        };
        assert!(
            by_name("rocks") > by_name("grass"),
            "rocks stay warmer at night"
        );
    }
}
