//! How a face looks to each sensor: RGB albedo, LiDAR reflectivity (its own gains, sometimes
//! inverted against the albedo or patterned on its own), and temperature (sharing only some
//! boundaries with the other two, with features of its own).

use super::pattern::Pattern;
use serde::{Deserialize, Serialize};

/// Exponent of the cosine incidence term of the LiDAR return.
const INCIDENCE_EXPONENT: f64 = 0.8;

/// How the LiDAR reflectivity of a face follows its look.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LidarMode {
    /// Follows the visible albedo (paper, paint seen alike at 905 nm).
    Follow,
    /// Inverted against it (inks dark in the visible and bright in the near infrared).
    Inverted,
    /// Blind to the visible pattern.
    Flat,
    /// A pattern of its own (retro-reflective tape, coatings).
    Own(Pattern),
}

/// LiDAR response of a face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LidarResponse {
    /// Reflectivity (0..255 scale) of the base.
    pub base: f64,
    /// Swing of the pattern, reflectivity units.
    pub gain: f64,
    /// How the pattern is seen.
    pub mode: LidarMode,
}

/// A warm or cold spot only the thermal camera sees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThermalSpot {
    /// Centre on the face, metres.
    pub at: (f64, f64),
    /// Radius (1 sigma), metres.
    pub radius_m: f64,
    /// Amplitude, kelvin.
    pub amplitude_k: f64,
}

/// Thermal response of a face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThermalResponse {
    /// Temperature of the face, Celsius.
    pub base_c: f64,
    /// Contrast given to the visible pattern (emissivity of inks), kelvin.
    pub shared_k: f64,
    /// A pattern only the thermal camera sees (heating wires, damp).
    pub own: Pattern,
    /// Its contrast, kelvin.
    pub own_k: f64,
    /// Vertical gradient (warm air rising), kelvin per metre of height.
    pub per_m_up_k: f64,
    /// Spots.
    pub spots: Vec<ThermalSpot>,
}

/// How a face looks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Appearance {
    /// Base RGB albedo.
    pub colour: [f64; 3],
    /// RGB albedo where the pattern is 1.
    pub ink: [f64; 3],
    /// The visible pattern.
    pub pattern: Pattern,
    /// LiDAR response.
    pub lidar: LidarResponse,
    /// Thermal response.
    pub thermal: ThermalResponse,
}

fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

/// Luma of an RGB albedo.
pub fn luma(c: [f64; 3]) -> f64 {
    0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]
}

impl Appearance {
    /// RGB albedo at face position (a, b).
    pub fn albedo(&self, a: f64, b: f64) -> [f64; 3] {
        lerp3(self.colour, self.ink, self.pattern.value(a, b))
    }

    /// Mean reflectivity (0..255) at (a, b) for a beam meeting the face at `cos_incidence`.
    pub fn reflectivity(&self, a: f64, b: f64, cos_incidence: f64) -> f64 {
        let p = match &self.lidar.mode {
            LidarMode::Follow => {
                let (c, i) = (luma(self.colour), luma(self.ink));
                let v = self.pattern.value(a, b);
                (c + (i - c) * v) / c.max(i).max(1e-6)
            }
            LidarMode::Inverted => {
                let (c, i) = (luma(self.colour), luma(self.ink));
                let v = self.pattern.value(a, b);
                1.0 - (c + (i - c) * v) / c.max(i).max(1e-6)
            }
            LidarMode::Flat => 0.0,
            LidarMode::Own(own) => own.value(a, b),
        };
        let incidence = cos_incidence.clamp(0.0, 1.0).powf(INCIDENCE_EXPONENT);
        ((self.lidar.base + self.lidar.gain * p) * incidence).clamp(0.0, 255.0)
    }

    /// Temperature (Celsius) at (a, b) of a point `height_m` above the floor.
    pub fn temperature_c(&self, a: f64, b: f64, height_m: f64) -> f64 {
        let t = &self.thermal;
        let spots: f64 = t
            .spots
            .iter()
            .map(|s| {
                let d2 = (a - s.at.0).powi(2) + (b - s.at.1).powi(2);
                s.amplitude_k * (-0.5 * d2 / (s.radius_m * s.radius_m)).exp()
            })
            .sum();
        t.base_c
            + t.shared_k * self.pattern.value(a, b)
            + t.own_k * t.own.value(a, b)
            + t.per_m_up_k * height_m
            + spots
    }
}
