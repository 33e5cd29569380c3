//! Planar paths integrated from a speed and a heading, finely tabulated and interpolated.

/// Gauss-Legendre 5-point nodes on [-1, 1].
const GL_NODES: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683,
    0.0,
    0.538_469_310_105_683,
    0.906_179_845_938_664,
];
/// Gauss-Legendre 5-point weights.
const GL_WEIGHTS: [f64; 5] = [
    0.236_926_885_056_189,
    0.478_628_670_499_366,
    0.568_888_888_888_889,
    0.478_628_670_499_366,
    0.236_926_885_056_189,
];

/// One knot: position x, y, distance travelled s, and their rates.
#[derive(Clone, Copy, Debug, Default)]
struct Knot {
    p: [f64; 3],
    d: [f64; 3],
}

/// A path in the plane, x(t) = integral of v cos(yaw), y(t) = integral of v sin(yaw), with the
/// travelled distance s(t); knots every `dt` seconds (Gauss-Legendre per step, error far below
/// a micrometre) and cubic Hermite interpolation between them.
#[derive(Clone)]
pub(crate) struct PlanarPath {
    t_first: f64,
    dt: f64,
    knots: Vec<Knot>,
}

impl std::fmt::Debug for PlanarPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlanarPath")
            .field("span_s", &self.span())
            .field("dt", &self.dt)
            .finish_non_exhaustive()
    }
}

impl PlanarPath {
    /// Integrates from `t_first` to at least `t_last` (seconds) with the position and distance
    /// zero at time `t_zero` (a knot: `t_zero - t_first` must be a multiple of `dt`).
    pub fn integrate(
        t_first: f64,
        t_last: f64,
        t_zero: f64,
        dt: f64,
        speed: impl Fn(f64) -> f64,
        yaw: impl Fn(f64) -> f64,
    ) -> Self {
        let rate = |t: f64| {
            let (v, a) = (speed(t), yaw(t));
            [v * a.cos(), v * a.sin(), v]
        };
        let n = ((t_last - t_first) / dt).ceil().max(1.0) as usize + 1;
        let mut knots = Vec::with_capacity(n);
        let mut p = [0.0; 3];
        knots.push(Knot {
            p,
            d: rate(t_first),
        });
        for i in 1..n {
            let (a, b) = (t_first + (i - 1) as f64 * dt, t_first + i as f64 * dt);
            let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
            for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
                let r = rate(mid + half * x);
                for (pk, rk) in p.iter_mut().zip(r) {
                    *pk += w * half * rk;
                }
            }
            knots.push(Knot { p, d: rate(b) });
        }
        let zero_index = (((t_zero - t_first) / dt).round().max(0.0) as usize).min(n - 1);
        let p0 = knots[zero_index].p;
        for knot in &mut knots {
            for (pk, p0k) in knot.p.iter_mut().zip(p0) {
                *pk -= p0k;
            }
        }
        Self { t_first, dt, knots }
    }

    /// Time range covered, seconds.
    pub fn span(&self) -> (f64, f64) {
        (
            self.t_first,
            self.t_first + (self.knots.len() - 1) as f64 * self.dt,
        )
    }

    /// (x, y, s) at time `t`, clamped to the covered range.
    pub fn at(&self, t: f64) -> [f64; 3] {
        let last = self.knots.len() - 1;
        let f = ((t - self.t_first) / self.dt).clamp(0.0, last as f64);
        let i = (f.floor() as usize).min(last.saturating_sub(1));
        let (k0, k1) = (self.knots[i], self.knots[(i + 1).min(last)]);
        let u = f - i as f64;
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        std::array::from_fn(|k| {
            h00 * k0.p[k] + h10 * self.dt * k0.d[k] + h01 * k1.p[k] + h11 * self.dt * k1.d[k]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_is_integrated_exactly() {
        // Unit speed, yaw = t: a unit circle through the origin.
        let path = PlanarPath::integrate(-1.0, 10.0, 0.0, 0.01, |_| 1.0, |t| t);
        for t in [0.0, 0.123, 3.3, 9.99] {
            let [x, y, s] = path.at(t);
            assert!((x - t.sin()).abs() < 1e-9, "x at {t}");
            assert!((y - (1.0 - t.cos())).abs() < 1e-9, "y at {t}");
            assert!((s - t).abs() < 1e-9);
        }
        let [x, _, _] = path.at(-0.5);
        assert!((x - (-0.5f64).sin()).abs() < 1e-9);
    }
}
