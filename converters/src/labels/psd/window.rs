//! Tapers as `scipy.signal.get_window` computes them (same formulas, same operation order, so
//! they agree to the last bit or two).

use super::PsdError;
use std::f64::consts::PI;

/// The Tukey alpha of `get_window("tukey", n)` (scipy's default).
pub const DEFAULT_TUKEY_ALPHA: f64 = 0.5;

/// The window names [`Window::parse`] accepts (scipy's aliases and a `_periodic` suffix too).
pub const SUPPORTED_WINDOWS: &str =
    "hann, hamming, blackman, boxcar, bartlett, flattop, tukey (alpha 0.5)";

/// Hamming's alpha (`scipy.signal.windows.hamming`).
const HAMMING_ALPHA: f64 = 0.54;
/// Hann's alpha (`scipy.signal.windows.hann` = general_hamming(0.5)).
const HANN_ALPHA: f64 = 0.5;
/// `scipy.signal.windows.blackman` cosine coefficients.
const BLACKMAN: [f64; 3] = [0.42, 0.50, 0.08];
/// `scipy.signal.windows.flattop` cosine coefficients.
const FLATTOP: [f64; 5] = [
    0.21557895,
    0.41663158,
    0.277263158,
    0.083578947,
    0.006947368,
];
/// The suffix scipy 1.17 accepts to ask for the DFT-even (periodic) window explicitly.
const PERIODIC_SUFFIX: &str = "_periodic";

/// A taper applied to every segment. [`Window::coefficients`] is the periodic ("DFT-even")
/// form, `get_window(name, n)` with its default `fftbins=True`, which is what `welch` uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// Hann (raised cosine), scipy's `welch` default.
    Hann,
    /// Hamming (0.54 - 0.46 cos).
    Hamming,
    /// Blackman (0.42, 0.5, 0.08).
    Blackman,
    /// Rectangular (all ones).
    Boxcar,
    /// Bartlett (triangular with zero end points).
    Bartlett,
    /// Flat top (5-term cosine; accurate amplitudes with `scaling = spectrum`).
    Flattop,
    /// Tukey (tapered cosine) with the given alpha (fraction of the window inside the taper);
    /// alpha <= 0 is a boxcar, alpha >= 1 a Hann, as in scipy.
    Tukey(f64),
}

impl Window {
    /// The window of a `scipy.signal.get_window` name: `hann`, `hamming`, `blackman`,
    /// `boxcar`, `bartlett`, `flattop`, `tukey` (alpha [`DEFAULT_TUKEY_ALPHA`]), scipy's aliases
    /// (`han`, `ham`, `hamm`, `black`, `blk`, `box`, `ones`, `rect`, `rectangular`, `bart`,
    /// `brt`, `flat`, `flt`, `tuk`), each optionally with the suffix `_periodic`.
    pub fn parse(name: &str) -> Result<Window, PsdError> {
        let base = name.strip_suffix(PERIODIC_SUFFIX).unwrap_or(name);
        let w = match base {
            "hann" | "han" => Window::Hann,
            "hamming" | "hamm" | "ham" => Window::Hamming,
            "blackman" | "black" | "blk" => Window::Blackman,
            "boxcar" | "box" | "ones" | "rect" | "rectangular" => Window::Boxcar,
            "bartlett" | "bart" | "brt" => Window::Bartlett,
            "flattop" | "flat" | "flt" => Window::Flattop,
            "tukey" | "tuk" => Window::Tukey(DEFAULT_TUKEY_ALPHA),
            _ => {
                return Err(PsdError::UnknownWindow {
                    name: name.to_string(),
                    supported: SUPPORTED_WINDOWS,
                })
            }
        };
        Ok(w)
    }

    /// The canonical scipy name (`tukey` for every alpha).
    pub fn name(&self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::Hamming => "hamming",
            Window::Blackman => "blackman",
            Window::Boxcar => "boxcar",
            Window::Bartlett => "bartlett",
            Window::Flattop => "flattop",
            Window::Tukey(_) => "tukey",
        }
    }

    /// Checks the window's parameter (a Tukey alpha must be finite).
    pub fn validate(&self) -> Result<(), PsdError> {
        match *self {
            Window::Tukey(a) if !a.is_finite() => Err(PsdError::BadTukeyAlpha(a)),
            _ => Ok(()),
        }
    }

    /// The `n` periodic coefficients, as `scipy.signal.get_window(name, n)` (`fftbins=True`):
    /// the symmetric window of length n + 1 without its last point. n = 1 gives `[1.0]`, n = 0
    /// nothing.
    pub fn coefficients(&self, n: usize) -> Vec<f64> {
        self.compute(n, false)
    }

    /// The `n` symmetric coefficients (`get_window(name, n, fftbins=False)`), for filter design
    /// and for checking against the textbook closed forms.
    pub fn coefficients_symmetric(&self, n: usize) -> Vec<f64> {
        self.compute(n, true)
    }

    fn compute(&self, n: usize, sym: bool) -> Vec<f64> {
        // scipy's _len_guards: lengths 0 and 1 are all ones, before any extension.
        if n <= 1 {
            return vec![1.0; n];
        }
        // scipy's _extend / _truncate: a periodic window is the symmetric one of n + 1 points
        // without its last.
        let m = if sym { n } else { n + 1 };
        let mut w = match *self {
            Window::Hann => general_cosine(m, &[HANN_ALPHA, 1.0 - HANN_ALPHA]),
            Window::Hamming => general_cosine(m, &[HAMMING_ALPHA, 1.0 - HAMMING_ALPHA]),
            Window::Blackman => general_cosine(m, &BLACKMAN),
            Window::Flattop => general_cosine(m, &FLATTOP),
            Window::Boxcar => vec![1.0; m],
            Window::Bartlett => bartlett(m),
            Window::Tukey(alpha) => {
                if alpha <= 0.0 {
                    vec![1.0; m]
                } else if alpha >= 1.0 {
                    general_cosine(m, &[HANN_ALPHA, 1.0 - HANN_ALPHA])
                } else {
                    tukey(m, alpha)
                }
            }
        };
        w.truncate(n);
        w
    }
}

/// `scipy.signal.windows.general_cosine` (symmetric, m >= 2): sum of a[k] cos(k x) over
/// x = linspace(-pi, pi, m), accumulated from zero in the order scipy does.
fn general_cosine(m: usize, a: &[f64]) -> Vec<f64> {
    let step = (PI - -PI) / (m - 1) as f64;
    (0..m)
        .map(|i| {
            // numpy.linspace: i * step + start, the last point exactly stop.
            let fac = if i == m - 1 {
                PI
            } else {
                i as f64 * step + -PI
            };
            a.iter()
                .enumerate()
                .fold(0.0, |w, (k, &ak)| w + ak * (k as f64 * fac).cos())
        })
        .collect()
}

/// `scipy.signal.windows.bartlett` (symmetric, m >= 2).
fn bartlett(m: usize) -> Vec<f64> {
    let d = (m - 1) as f64;
    (0..m)
        .map(|i| {
            let n = i as f64;
            if n <= d / 2.0 {
                2.0 * n / d
            } else {
                2.0 - 2.0 * n / d
            }
        })
        .collect()
}

/// `scipy.signal.windows.tukey` (symmetric, m >= 2, 0 < alpha < 1).
fn tukey(m: usize, alpha: f64) -> Vec<f64> {
    let d = (m - 1) as f64;
    // int(math.floor(alpha * (M - 1) / 2.0)); alpha < 1 keeps it below (m - 1) / 2.
    let width = (alpha * d / 2.0).floor() as usize;
    (0..m)
        .map(|i| {
            let n = i as f64;
            if i <= width {
                0.5 * (1.0 + (PI * (-1.0 + 2.0 * n / alpha / d)).cos())
            } else if i < m - width - 1 {
                1.0
            } else {
                0.5 * (1.0 + (PI * (-2.0 / alpha + 1.0 + 2.0 * n / alpha / d)).cos())
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-14;

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() < TOL, "coefficient {i}: {x} vs {y}");
        }
    }

    #[test]
    fn closed_forms_symmetric() {
        let m = 9;
        let d = (m - 1) as f64;
        let t = |f: &dyn Fn(f64) -> f64| (0..m).map(|i| f(i as f64)).collect::<Vec<_>>();
        let c = |k: f64, n: f64| (2.0 * PI * k * n / d).cos();
        close(
            &Window::Hann.coefficients_symmetric(m),
            &t(&|n| 0.5 - 0.5 * c(1.0, n)),
        );
        close(
            &Window::Hamming.coefficients_symmetric(m),
            &t(&|n| 0.54 - 0.46 * c(1.0, n)),
        );
        close(
            &Window::Blackman.coefficients_symmetric(m),
            &t(&|n| 0.42 - 0.5 * c(1.0, n) + 0.08 * c(2.0, n)),
        );
        close(
            &Window::Flattop.coefficients_symmetric(m),
            &t(&|n| {
                FLATTOP[0] - FLATTOP[1] * c(1.0, n) + FLATTOP[2] * c(2.0, n)
                    - FLATTOP[3] * c(3.0, n)
                    + FLATTOP[4] * c(4.0, n)
            }),
        );
        close(
            &Window::Bartlett.coefficients_symmetric(m),
            &t(&|n| 1.0 - (2.0 * n / d - 1.0).abs()),
        );
        close(&Window::Boxcar.coefficients_symmetric(m), &[1.0; 9]);
    }

    #[test]
    fn periodic_is_symmetric_of_one_more_truncated() {
        let n = 8;
        // Hann periodic: 0.5 - 0.5 cos(2 pi k / n).
        let want: Vec<f64> = (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * PI * k as f64 / n as f64).cos())
            .collect();
        close(&Window::Hann.coefficients(n), &want);
        for w in [
            Window::Hamming,
            Window::Blackman,
            Window::Bartlett,
            Window::Flattop,
            Window::Tukey(0.3),
        ] {
            let s = w.coefficients_symmetric(n + 1);
            close(&w.coefficients(n), &s[..n]);
        }
        assert_eq!(Window::Hann.coefficients(1), vec![1.0]);
        assert!(Window::Hann.coefficients(0).is_empty());
        assert_eq!(Window::Hann.coefficients(2), vec![0.0, 1.0]);
    }

    #[test]
    fn tukey_limits_and_shape() {
        let m = 11;
        close(
            &Window::Tukey(0.0).coefficients_symmetric(m),
            &Window::Boxcar.coefficients_symmetric(m),
        );
        close(
            &Window::Tukey(1.0).coefficients_symmetric(m),
            &Window::Hann.coefficients_symmetric(m),
        );
        // alpha 0.5, m 11: width floor(0.5 * 10 / 2) = 2; flat in the middle, symmetric.
        let w = Window::Tukey(0.5).coefficients_symmetric(m);
        assert!(w[0].abs() < TOL && w[10].abs() < TOL);
        for (i, &v) in w.iter().enumerate().take(8).skip(3) {
            assert_eq!(v, 1.0, "flat part at {i}");
        }
        for i in 0..m {
            assert!((w[i] - w[m - 1 - i]).abs() < TOL);
        }
        // 0.5 (1 + cos(pi (-1 + 2 n / (alpha (m - 1))))) at n = 1: 0.5 (1 + cos(-0.6 pi)).
        assert!((w[1] - 0.5 * (1.0 + (-0.6 * PI).cos())).abs() < TOL);
    }

    #[test]
    fn names() {
        for name in [
            "hann", "hamming", "blackman", "boxcar", "bartlett", "flattop", "tukey",
        ] {
            let w = Window::parse(name).expect("known");
            assert_eq!(w.name(), name);
        }
        assert_eq!(Window::parse("hann_periodic"), Ok(Window::Hann));
        assert_eq!(Window::parse("tukey"), Ok(Window::Tukey(0.5)));
        let e = Window::parse("kaiser").expect_err("unknown").to_string();
        assert!(e.contains("kaiser") && e.contains("flattop"), "{e}");
        assert!(Window::Tukey(f64::NAN).validate().is_err());
    }
}
