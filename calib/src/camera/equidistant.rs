//! Kannala-Brandt fisheye distortion as ROS `equidistant` / OpenCV `cv::fisheye`: a ray at
//! angle theta from the optical axis lands at distorted radius
//!
//! ```text
//! theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//! (xd, yd) = theta_d (X, Y) / sqrt(X^2 + Y^2)
//! ```
//!
//! As in OpenCV, only rays in front of the camera (Z > 0, theta < 90 degrees) are modelled;
//! the valid domain also ends where theta_d stops increasing with theta.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Point3, Vector3};

use super::poly;

/// The four Kannala-Brandt coefficients.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Equidistant {
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub k4: f64,
}

impl Equidistant {
    /// Largest theta of the valid domain (exclusive).
    pub(crate) fn theta_limit(&self) -> f64 {
        // d theta_d / d theta = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 + 9 k4 s^4, s = theta^2
        let slope = self.slope_coefficients();
        let cap = FRAC_PI_2 * FRAC_PI_2;
        poly::first_positive_root(&slope, cap).unwrap_or(cap).sqrt()
    }

    fn slope_coefficients(&self) -> [f64; 5] {
        [
            1.0,
            3.0 * self.k1,
            5.0 * self.k2,
            7.0 * self.k3,
            9.0 * self.k4,
        ]
    }

    fn theta_d(&self, theta: f64) -> f64 {
        theta * poly::eval(&[1.0, self.k1, self.k2, self.k3, self.k4], theta * theta)
    }

    /// Distorted normalised point of a camera-frame point; None behind the camera or outside
    /// the valid domain.
    pub(crate) fn distort(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        let in_front = p.z > 0.0 && p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
        let rho = p.x.hypot(p.y);
        let theta = rho.atan2(p.z);
        if !in_front || theta.is_nan() || theta >= self.theta_limit() {
            return None;
        }
        if rho == 0.0 {
            return Some((0.0, 0.0));
        }
        let scale = self.theta_d(theta) / rho;
        Some((p.x * scale, p.y * scale))
    }

    /// Ray (not normalised) through the distorted normalised point (xd, yd); None outside
    /// the valid domain or if theta_d cannot be inverted to `tolerance`.
    pub(crate) fn undistort_ray(&self, xd: f64, yd: f64, tolerance: f64) -> Option<Vector3<f64>> {
        if !(xd.is_finite() && yd.is_finite()) {
            return None;
        }
        let rd = xd.hypot(yd);
        if rd == 0.0 {
            return Some(Vector3::z());
        }
        let slope = self.slope_coefficients();
        let h = |t: f64| (self.theta_d(t), poly::eval(&slope, t * t));
        let limit = self.theta_limit();
        let theta = poly::solve_increasing(h, rd, limit)?;
        let converged = (self.theta_d(theta) - rd).abs() <= tolerance;
        if theta >= limit || !converged {
            return None;
        }
        let (sin, cos) = theta.sin_cos();
        Some(Vector3::new(sin * xd / rd, sin * yd / rd, cos))
    }
}
