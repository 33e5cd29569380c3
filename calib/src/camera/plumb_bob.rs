//! OpenCV / ROS `plumb_bob` (Brown-Conrady radial-tangential) distortion in normalised
//! coordinates (x, y) = (X / Z, Y / Z):
//!
//! ```text
//! r2 = x^2 + y^2,  radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
//! xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//! yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//! ```
//!
//! The valid domain is where the radial map r -> r radial(r^2) still increases (beyond it the
//! image folds back on itself) and the Jacobian of the full map is positive.

use super::poly;

/// Largest r2 = (X/Z)^2 + (Y/Z)^2 considered (r = 100: 89.4 degrees off axis).
const MAX_R2: f64 = 1.0e4;
/// Newton steps at most when undistorting.
const MAX_NEWTON_STEPS: usize = 50;
/// Step halvings at most in one damped Newton step.
const MAX_HALVINGS: usize = 40;
/// Residual (normalised coordinates) below which the Newton iteration stops early.
const RESIDUAL_STOP: f64 = 1.0e-15;

/// The five plumb_bob coefficients.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlumbBob {
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
    pub k3: f64,
}

impl PlumbBob {
    /// Largest r2 of the valid radial domain (exclusive).
    pub(crate) fn r2_limit(&self) -> f64 {
        // d/dr (r radial(r^2)) = 1 + 3 k1 r2 + 5 k2 r2^2 + 7 k3 r2^3
        let slope = [1.0, 3.0 * self.k1, 5.0 * self.k2, 7.0 * self.k3];
        poly::first_positive_root(&slope, MAX_R2).unwrap_or(MAX_R2)
    }

    fn radial(&self, r2: f64) -> f64 {
        poly::eval(&[1.0, self.k1, self.k2, self.k3], r2)
    }

    /// The distorted normalised point, without domain checks.
    fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = self.radial(r2);
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Jacobian [[dxd/dx, dxd/dy], [dyd/dx, dyd/dy]].
    fn jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        let r2 = x * x + y * y;
        let radial = self.radial(r2);
        let d_radial = self.k1 + 2.0 * self.k2 * r2 + 3.0 * self.k3 * r2 * r2;
        let cross = 2.0 * x * y * d_radial + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        [
            [
                radial + 2.0 * x * x * d_radial + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
                cross,
            ],
            [
                cross,
                radial + 2.0 * y * y * d_radial + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
            ],
        ]
    }

    fn in_domain(&self, x: f64, y: f64, r2_limit: f64) -> bool {
        let j = self.jacobian(x, y);
        x * x + y * y < r2_limit && j[0][0] * j[1][1] - j[0][1] * j[1][0] > 0.0
    }

    /// Distorted normalised point; None outside the valid domain.
    pub(crate) fn distort(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        if !(x.is_finite() && y.is_finite() && self.in_domain(x, y, self.r2_limit())) {
            return None;
        }
        Some(self.apply(x, y))
    }

    /// Undistorted normalised point whose distortion is (xd, yd) within `tolerance`; None if
    /// there is none in the valid domain or the iteration does not get there.
    pub(crate) fn undistort(&self, xd: f64, yd: f64, tolerance: f64) -> Option<(f64, f64)> {
        if !(xd.is_finite() && yd.is_finite()) {
            return None;
        }
        let r2_limit = self.r2_limit();
        let (mut x, mut y) = self.radial_guess(xd, yd, r2_limit);
        let residual = |x: f64, y: f64| {
            let (u, v) = self.apply(x, y);
            (u - xd).hypot(v - yd)
        };
        let mut res = residual(x, y);
        for _ in 0..MAX_NEWTON_STEPS {
            if res < RESIDUAL_STOP {
                break;
            }
            let j = self.jacobian(x, y);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det.is_nan() || det <= 0.0 {
                return None;
            }
            let (u, v) = self.apply(x, y);
            let (ex, ey) = (xd - u, yd - v);
            let dx = (j[1][1] * ex - j[0][1] * ey) / det;
            let dy = (j[0][0] * ey - j[1][0] * ex) / det;
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..MAX_HALVINGS {
                let (cx, cy) = (x + step * dx, y + step * dy);
                if self.in_domain(cx, cy, r2_limit) {
                    let cres = residual(cx, cy);
                    if cres < res {
                        (x, y, res) = (cx, cy, cres);
                        accepted = true;
                        break;
                    }
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        (res <= tolerance && self.in_domain(x, y, r2_limit)).then_some((x, y))
    }

    /// Start point: the radial part inverted exactly along the ray through (xd, yd).
    fn radial_guess(&self, xd: f64, yd: f64, r2_limit: f64) -> (f64, f64) {
        let rd = xd.hypot(yd);
        if rd == 0.0 {
            return (0.0, 0.0);
        }
        let r_limit = r2_limit.sqrt();
        let slope = [1.0, 3.0 * self.k1, 5.0 * self.k2, 7.0 * self.k3];
        let h = |r: f64| (r * self.radial(r * r), poly::eval(&slope, r * r));
        // Beyond the radial domain: start just inside it and let Newton decide.
        let r = poly::solve_increasing(h, rd, r_limit).unwrap_or(r_limit * (1.0 - 1e-9));
        (xd * r / rd, yd * r / rd)
    }
}
