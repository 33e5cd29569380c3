//! The lens distortion models and their ROS `camera_info` spellings.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::equidistant::Equidistant;
use super::plumb_bob::PlumbBob;
use crate::CalibError;

/// ROS name of the radial-tangential model.
pub const ROS_PLUMB_BOB: &str = "plumb_bob";
/// ROS name of the 8-coefficient rational model (read only when it reduces to plumb_bob).
pub const ROS_RATIONAL_POLYNOMIAL: &str = "rational_polynomial";
/// ROS name of the Kannala-Brandt fisheye model.
pub const ROS_EQUIDISTANT: &str = "equidistant";
/// The distortion model names [`Distortion::from_ros`] accepts, for messages.
const ROS_MODELS: &str = "plumb_bob, rational_polynomial, equidistant, none or \"\"";

/// How a lens bends rays away from the pinhole model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Distortion {
    /// An ideal pinhole.
    None,
    /// OpenCV / ROS plumb_bob: k1 k2 p1 p2 k3 (radial-tangential).
    PlumbBob {
        /// Radial r^2 coefficient.
        k1: f64,
        /// Radial r^4 coefficient.
        k2: f64,
        /// First tangential coefficient.
        p1: f64,
        /// Second tangential coefficient.
        p2: f64,
        /// Radial r^6 coefficient.
        k3: f64,
    },
    /// Kannala-Brandt fisheye as ROS `equidistant` / OpenCV fisheye: k1..k4.
    Equidistant {
        /// theta^3 coefficient.
        k1: f64,
        /// theta^5 coefficient.
        k2: f64,
        /// theta^7 coefficient.
        k3: f64,
        /// theta^9 coefficient.
        k4: f64,
    },
}

impl Distortion {
    /// Parses a camera_info `distortion_model` and `D`.
    ///
    /// - `plumb_bob`: D of 5 (k1 k2 p1 p2 k3); 4 (k3 = 0) and 8 whose last three (the rational
    ///   k4 k5 k6) are zero are accepted as OpenCV does; an empty D means no distortion
    ///   coefficients (all zero).
    /// - `rational_polynomial`: D of 8 only when k4 k5 k6 are zero (then it is plumb_bob);
    ///   the full rational model is not implemented.
    /// - `equidistant`: D of 4 (k1..k4), or empty (all zero).
    /// - `""` or `none`: D empty or all zero.
    pub fn from_ros(model: &str, d: &[f64]) -> Result<Distortion, CalibError> {
        let bad = |expected: &'static str, found: String| CalibError::BadDistortion {
            model: model.to_owned(),
            expected,
            found,
        };
        if let Some(i) = d.iter().position(|v| !v.is_finite()) {
            return Err(bad("finite coefficients", format!("D[{i}] = {}", d[i])));
        }
        let count = || format!("{} coefficients", d.len());
        match model {
            ROS_PLUMB_BOB | ROS_RATIONAL_POLYNOMIAL => {
                let expected = if model == ROS_PLUMB_BOB {
                    "5 coefficients (k1 k2 p1 p2 k3), or 4, 8 or none"
                } else {
                    "8 coefficients (k1 k2 p1 p2 k3 k4 k5 k6)"
                };
                let c: [f64; 5] = match (model, d.len()) {
                    (ROS_PLUMB_BOB, 0) => [0.0; 5],
                    (ROS_PLUMB_BOB, 4) => [d[0], d[1], d[2], d[3], 0.0],
                    (ROS_PLUMB_BOB, 5) => [d[0], d[1], d[2], d[3], d[4]],
                    (_, 8) => {
                        if d[5..].iter().any(|&v| v != 0.0) {
                            return Err(bad(
                                "k4 k5 k6 = 0 (the rational model's denominator is not supported)",
                                format!("k4 k5 k6 = {} {} {}", d[5], d[6], d[7]),
                            ));
                        }
                        [d[0], d[1], d[2], d[3], d[4]]
                    }
                    _ => return Err(bad(expected, count())),
                };
                Ok(Distortion::PlumbBob {
                    k1: c[0],
                    k2: c[1],
                    p1: c[2],
                    p2: c[3],
                    k3: c[4],
                })
            }
            ROS_EQUIDISTANT => match d.len() {
                0 => Ok(Distortion::Equidistant {
                    k1: 0.0,
                    k2: 0.0,
                    k3: 0.0,
                    k4: 0.0,
                }),
                4 => Ok(Distortion::Equidistant {
                    k1: d[0],
                    k2: d[1],
                    k3: d[2],
                    k4: d[3],
                }),
                _ => Err(bad("4 coefficients (k1 k2 k3 k4)", count())),
            },
            "" | "none" => {
                if d.iter().any(|&v| v != 0.0) {
                    Err(bad("no or only zero coefficients", format!("{d:?}")))
                } else {
                    Ok(Distortion::None)
                }
            }
            other => Err(CalibError::UnknownDistortionModel {
                model: other.to_owned(),
                expected: ROS_MODELS,
            }),
        }
    }

    /// The camera_info spelling: (`distortion_model`, `D`). [`Distortion::None`] is written as
    /// `plumb_bob` with five zeros, the form every ROS consumer reads.
    pub fn ros(&self) -> (&'static str, Vec<f64>) {
        match *self {
            Distortion::None => (ROS_PLUMB_BOB, vec![0.0; 5]),
            Distortion::PlumbBob { .. } => (ROS_PLUMB_BOB, self.coefficients()),
            Distortion::Equidistant { .. } => (ROS_EQUIDISTANT, self.coefficients()),
        }
    }

    /// The coefficients in ROS order (empty for [`Distortion::None`]).
    pub fn coefficients(&self) -> Vec<f64> {
        match *self {
            Distortion::None => Vec::new(),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => vec![k1, k2, p1, p2, k3],
            Distortion::Equidistant { k1, k2, k3, k4 } => vec![k1, k2, k3, k4],
        }
    }

    /// Distorted normalised image point of a camera-frame point; None behind the camera
    /// (Z <= 0) or outside the model's valid domain.
    pub(crate) fn distort_point(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        match *self {
            Distortion::None => (p.z > 0.0).then(|| (p.x / p.z, p.y / p.z)),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => {
                let plumb_bob = PlumbBob { k1, k2, p1, p2, k3 };
                (p.z > 0.0)
                    .then(|| plumb_bob.distort(p.x / p.z, p.y / p.z))
                    .flatten()
            }
            Distortion::Equidistant { k1, k2, k3, k4 } => Equidistant { k1, k2, k3, k4 }.distort(p),
        }
        .filter(|(x, y)| x.is_finite() && y.is_finite())
    }

    /// Ray (not normalised, Z > 0) through a distorted normalised image point; None outside
    /// the valid domain or when undistortion does not converge to `tolerance`.
    pub(crate) fn undistort_ray(&self, xd: f64, yd: f64, tolerance: f64) -> Option<Vector3<f64>> {
        if !(xd.is_finite() && yd.is_finite()) {
            return None;
        }
        match *self {
            Distortion::None => Some(Vector3::new(xd, yd, 1.0)),
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => PlumbBob { k1, k2, p1, p2, k3 }
                .undistort(xd, yd, tolerance)
                .map(|(x, y)| Vector3::new(x, y, 1.0)),
            Distortion::Equidistant { k1, k2, k3, k4 } => {
                Equidistant { k1, k2, k3, k4 }.undistort_ray(xd, yd, tolerance)
            }
        }
    }
}
