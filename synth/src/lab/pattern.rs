//! Surface patterns: a value in [0, 1] at each point of a face (metres in the face).

use crate::noise::{hash3, unit_f64};
use serde::{Deserialize, Serialize};

/// How a face is patterned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Pattern {
    /// No pattern: 0 everywhere.
    Plain,
    /// Parallel stripes.
    Stripes {
        /// Period, metres.
        period_m: f64,
        /// Direction of the stripes, radians.
        angle: f64,
        /// Fraction of a period at 1.
        duty: f64,
    },
    /// A checkerboard.
    Checker {
        /// Square side, metres.
        side_m: f64,
    },
    /// Smooth value noise (stains, wood grain, concrete).
    Blobs {
        /// Feature size, metres.
        scale_m: f64,
        /// Seed of the lattice.
        seed: u64,
    },
    /// Printed blocks on a margin (a poster: text lines, pictures).
    Print {
        /// Cell size, metres.
        cell_m: f64,
        /// Seed of the block layout.
        seed: u64,
        /// Fraction of cells inked.
        fill: f64,
    },
}

fn smooth(x: f64) -> f64 {
    x * x * (3.0 - 2.0 * x)
}

fn lattice(seed: u64, i: i64, j: i64) -> f64 {
    unit_f64(hash3(seed, i as u64, j as u64))
}

impl Pattern {
    /// The pattern value at face position (a, b).
    pub fn value(&self, a: f64, b: f64) -> f64 {
        match *self {
            Pattern::Plain => 0.0,
            Pattern::Stripes {
                period_m,
                angle,
                duty,
            } => {
                let (s, c) = angle.sin_cos();
                let x = (a * c + b * s) / period_m;
                f64::from(u8::from(x - x.floor() < duty))
            }
            Pattern::Checker { side_m } => {
                let i = (a / side_m).floor() as i64 + (b / side_m).floor() as i64;
                f64::from(u8::from(i.rem_euclid(2) == 0))
            }
            Pattern::Blobs { scale_m, seed } => {
                let (x, y) = (a / scale_m, b / scale_m);
                let (i, j) = (x.floor() as i64, y.floor() as i64);
                let (fx, fy) = (smooth(x - x.floor()), smooth(y - y.floor()));
                let v00 = lattice(seed, i, j);
                let v10 = lattice(seed, i + 1, j);
                let v01 = lattice(seed, i, j + 1);
                let v11 = lattice(seed, i + 1, j + 1);
                let v = v00 * (1.0 - fx) * (1.0 - fy)
                    + v10 * fx * (1.0 - fy)
                    + v01 * (1.0 - fx) * fy
                    + v11 * fx * fy;
                smooth(v)
            }
            Pattern::Print { cell_m, seed, fill } => {
                let (i, j) = ((a / cell_m).floor() as i64, (b / cell_m).floor() as i64);
                // Blocks span a few cells horizontally (words, pictures).
                let word = i.div_euclid(3);
                let inked = lattice(seed, word, j) < fill;
                // A gap between lines.
                let in_line = (b / cell_m) - (b / cell_m).floor() < 0.7;
                f64::from(u8::from(inked && in_line))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_stay_in_unit_range_and_vary() {
        let patterns = [
            Pattern::Stripes {
                period_m: 0.1,
                angle: 0.4,
                duty: 0.5,
            },
            Pattern::Checker { side_m: 0.07 },
            Pattern::Blobs {
                scale_m: 0.2,
                seed: 3,
            },
            Pattern::Print {
                cell_m: 0.04,
                seed: 9,
                fill: 0.5,
            },
        ];
        for p in patterns {
            let values: Vec<f64> = (0..400)
                .map(|k| p.value(f64::from(k % 20) * 0.013, f64::from(k / 20) * 0.017))
                .collect();
            assert!(values.iter().all(|v| (0.0..=1.0).contains(v)), "{p:?}");
            let (lo, hi) = values
                .iter()
                .fold((1.0f64, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
            assert!(hi - lo > 0.5, "{p:?} {lo} {hi}");
        }
        assert_eq!(Pattern::Plain.value(1.0, 2.0), 0.0);
    }
}
