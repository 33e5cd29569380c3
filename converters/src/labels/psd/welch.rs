//! Welch's method as `scipy.signal.welch` (SciPy 1.17, which computes it through
//! `ShortTimeFFT.spectrogram`): the same segments, detrend, window scaling, FFT, one-sided
//! doubling and averaging.

use super::{Detrend, PsdError, Window};
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

/// scipy's default segment length (`nperseg=None` with a named window).
pub const DEFAULT_NPERSEG: usize = 256;
/// One-sided bins other than DC (and Nyquist for an even FFT length) carry the power of their
/// negative-frequency twin too.
const ONE_SIDED_FACTOR: f64 = 2.0;

/// The parameters of [`welch`]; [`WelchOptions::new`] gives scipy's defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WelchOptions {
    /// Sampling rate (Hz), finite and > 0.
    pub fs: f64,
    /// Segment length (samples), >= 1. When the input is shorter, the input length is used
    /// instead, as scipy does (with a warning there; here [`Psd::shortened`] says so).
    pub nperseg: usize,
    /// Samples shared by consecutive segments; `None` is scipy's default, half the segment
    /// length actually used (`nperseg // 2`). Must be below that segment length.
    pub noverlap: Option<usize>,
    /// FFT length (zero padding of each windowed segment); `None` is the segment length used.
    pub nfft: Option<usize>,
    /// Taper applied to each segment (scipy's default is [`Window::Hann`]).
    pub window: Window,
    /// What is removed from each segment before windowing (scipy's default is
    /// [`Detrend::Constant`]).
    pub detrend: Detrend,
    /// `true`: `scaling='density'` (units²/Hz, scipy's default), scale 1 / (fs sum(w²));
    /// `false`: `scaling='spectrum'` (units²), scale 1 / sum(w)².
    pub scaling_density: bool,
    /// `true` (scipy's default for real input): bins 0..=nfft/2 with the interior doubled;
    /// `false`: all nfft bins in `numpy.fft.fftfreq` order (0, positive, then negative).
    pub onesided: bool,
    /// `false`: mean over the segments (scipy's default); `true`: median divided by scipy's
    /// bias factor (`_median_bias`), which makes it an estimate of the mean for chi-squared
    /// periodograms.
    pub average_median: bool,
}

impl WelchOptions {
    /// scipy's defaults at sampling rate `fs` and segment length `nperseg`: half overlap, Hann,
    /// constant detrend, density scaling, one-sided, mean.
    pub fn new(fs: f64, nperseg: usize) -> Self {
        WelchOptions {
            fs,
            nperseg,
            noverlap: None,
            nfft: None,
            window: Window::Hann,
            detrend: Detrend::Constant,
            scaling_density: true,
            onesided: true,
            average_median: false,
        }
    }
}

impl Default for WelchOptions {
    /// `scipy.signal.welch(x)`: fs 1, nperseg 256, and the defaults of [`WelchOptions::new`].
    fn default() -> Self {
        WelchOptions::new(1.0, DEFAULT_NPERSEG)
    }
}

/// A power spectral density (or power spectrum) and how it was computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Psd {
    /// Bin frequencies (Hz): `rfftfreq(nfft, 1/fs)` one-sided, `fftfreq(nfft, 1/fs)` two-sided.
    pub freqs: Vec<f64>,
    /// Power per bin (units²/Hz for density scaling, units² for spectrum scaling).
    pub power: Vec<f64>,
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Segment length used (the input length when it was shorter than the requested one).
    pub nperseg: usize,
    /// Overlap used (samples).
    pub noverlap: usize,
    /// FFT length used.
    pub nfft: usize,
    /// Number of segments averaged.
    pub segments: usize,
    /// Whether the input was shorter than the requested `nperseg`, so that `nperseg` became the
    /// input length (scipy's warning "nperseg = ... is greater than signal length").
    pub shortened: bool,
    /// Whether the spectrum is one-sided.
    pub onesided: bool,
}

impl Psd {
    /// Spacing of the bins (Hz), `freqs[1] - freqs[0]` (= fs / nfft), also when there is a single
    /// bin.
    pub fn bin_width(&self) -> f64 {
        bin_width(self.fs, self.nfft)
    }
}

/// numpy's `val = 1.0 / (n * d)` with `d = 1 / fs`.
fn bin_width(fs: f64, nfft: usize) -> f64 {
    1.0 / (nfft as f64 * (1.0 / fs))
}

/// The PSD of `x` by Welch's method, as `scipy.signal.welch(x, fs, window, nperseg, noverlap,
/// nfft, detrend, return_onesided, scaling, average=...)` for a real 1-D `x`:
///
/// - segments `x[p*step .. p*step + nperseg]`, `step = nperseg - noverlap`, for
///   `p < (len - noverlap) / step` (the samples after the last full segment are not used);
/// - each detrended, multiplied by the window scaled by 1/sqrt(fs sum(w²)) (density) or
///   1/sum(w) (spectrum), zero-padded to `nfft` and transformed;
/// - |X|², one-sided: every bin doubled but DC and, for an even `nfft`, Nyquist;
/// - mean over the segments, or the median divided by `_median_bias(segments)` (with a single
///   segment, that segment's periodogram as it is).
///
/// One FFT plan per call. Memory: the window, one segment and the FFT buffers, plus the output;
/// the median keeps every segment's periodogram (segments x bins values), as scipy does.
pub fn welch(x: &[f64], opts: &WelchOptions) -> Result<Psd, PsdError> {
    if !(opts.fs.is_finite() && opts.fs > 0.0) {
        return Err(PsdError::BadSamplingRate(opts.fs));
    }
    if opts.nperseg == 0 {
        return Err(PsdError::NpersegZero);
    }
    opts.window.validate()?;
    if x.is_empty() {
        return Err(PsdError::EmptyInput);
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(PsdError::NonFinite { index, value });
    }

    let n = x.len();
    let shortened = opts.nperseg > n;
    let nperseg = opts.nperseg.min(n);
    let noverlap = opts.noverlap.unwrap_or(nperseg / 2);
    if noverlap >= nperseg {
        return Err(PsdError::NoverlapTooLarge { noverlap, nperseg });
    }
    let nfft = opts.nfft.unwrap_or(nperseg);
    if nfft < nperseg {
        return Err(PsdError::NfftTooSmall { nfft, nperseg });
    }
    let step = nperseg - noverlap;
    // n >= nperseg > noverlap, so at least one segment.
    let segments = (n - noverlap) / step;

    // ShortTimeFFT.scale_to: the window itself carries the scale, so |X|² is already scaled.
    let mut win = opts.window.coefficients(nperseg);
    let fac = if opts.scaling_density {
        let energy: f64 = win.iter().map(|w| w * w).sum();
        1.0 / (energy / (1.0 / opts.fs)).sqrt()
    } else {
        1.0 / win.iter().sum::<f64>().abs()
    };
    win.iter_mut().for_each(|w| *w *= fac);

    let bins = if opts.onesided { nfft / 2 + 1 } else { nfft };
    // Bins doubled when one-sided: 1..bins-1 for an even nfft (Nyquist unpaired), 1..bins odd.
    let doubled = if !opts.onesided {
        0..0
    } else if nfft & 1 == 0 {
        1..bins - 1
    } else {
        1..bins
    };

    let fft = FftPlanner::<f64>::new().plan_fft_forward(nfft);
    let mut buf = vec![Complex::new(0.0, 0.0); nfft];
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    let mut seg = vec![0.0; nperseg];
    let mut acc = vec![0.0; bins];
    // Median: bin-major, so that each bin's values over the segments are contiguous.
    let mut all = if opts.average_median {
        vec![0.0; bins * segments]
    } else {
        Vec::new()
    };

    for p in 0..segments {
        let start = p * step;
        seg.copy_from_slice(&x[start..start + nperseg]);
        opts.detrend.apply(&mut seg);
        for (b, (s, w)) in buf.iter_mut().zip(seg.iter().zip(&win)) {
            *b = Complex::new(s * w, 0.0);
        }
        buf[nperseg..].fill(Complex::new(0.0, 0.0));
        fft.process_with_scratch(&mut buf, &mut scratch);
        for (k, c) in buf.iter().take(bins).enumerate() {
            let mut pw = c.re * c.re + c.im * c.im;
            if doubled.contains(&k) {
                pw *= ONE_SIDED_FACTOR;
            }
            if opts.average_median {
                all[k * segments + p] = pw;
            } else {
                acc[k] += pw;
            }
        }
    }

    if opts.average_median {
        let bias = if segments > 1 {
            median_bias(segments)
        } else {
            1.0
        };
        for (a, column) in acc.iter_mut().zip(all.chunks_exact_mut(segments)) {
            *a = median(column) / bias;
        }
    } else {
        let count = segments as f64;
        acc.iter_mut().for_each(|a| *a /= count);
    }

    let df = bin_width(opts.fs, nfft);
    let freqs = if opts.onesided {
        (0..bins).map(|k| k as f64 * df).collect()
    } else {
        // numpy.fft.fftfreq: 0..=(n-1)/2, then -(n/2)..-1.
        let positive = (nfft - 1) / 2 + 1;
        (0..nfft)
            .map(|k| {
                let i = if k < positive {
                    k as f64
                } else {
                    k as f64 - nfft as f64
                };
                i * df
            })
            .collect()
    };

    Ok(Psd {
        freqs,
        power: acc,
        fs: opts.fs,
        nperseg,
        noverlap,
        nfft,
        segments,
        shortened,
        onesided: opts.onesided,
    })
}

/// numpy.median of a non-empty slice (sorted in place): the middle value, or the mean of the
/// two middle values.
fn median(v: &mut [f64]) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        (v[m - 1] + v[m]) / 2.0
    }
}

/// scipy.signal._spectral_py._median_bias: the median of n chi-squared(2) periodograms over
/// their mean, 1 + sum over i = 2, 4, .. <= n - 1 of (1/(i + 1) - 1/i).
fn median_bias(n: usize) -> f64 {
    1.0 + (1..=(n - 1) / 2)
        .map(|k| {
            let i = 2.0 * k as f64;
            1.0 / (i + 1.0) - 1.0 / i
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Deterministic uniform(-1, 1) noise (splitmix64).
    fn noise(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = s;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^= z >> 31;
                (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect()
    }

    fn variance(x: &[f64]) -> f64 {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
    }

    fn opts(fs: f64, nperseg: usize, window: Window) -> WelchOptions {
        WelchOptions {
            window,
            ..WelchOptions::new(fs, nperseg)
        }
    }

    #[test]
    fn sinusoid_on_a_bin_peaks_there_and_its_power_is_its_variance() {
        // 10 Hz at fs 128 with nperseg 128: exactly bin 10, one full-length segment per 64-step.
        let (fs, n, f0, amp) = (128.0, 1024, 10.0, 3.0);
        let x: Vec<f64> = (0..n)
            .map(|i| amp * (2.0 * PI * f0 * i as f64 / fs).sin())
            .collect();
        for w in [Window::Boxcar, Window::Hann] {
            let psd = welch(&x, &opts(fs, 128, w)).expect("psd");
            assert_eq!(psd.segments, (1024 - 64) / 64);
            let peak = (0..psd.power.len())
                .max_by(|&a, &b| psd.power[a].total_cmp(&psd.power[b]))
                .expect("bins");
            assert_eq!(psd.freqs[peak], f0);
            // Density scaling: the sum of the PSD times df is the mean square, amp²/2.
            let total: f64 = psd.power.iter().sum::<f64>() * psd.bin_width();
            assert!(
                (total - amp * amp / 2.0).abs() < 1e-9,
                "{w:?}: {total} vs {}",
                amp * amp / 2.0
            );
        }
        // Spectrum scaling with a boxcar: the peak bin is the RMS² (amp²/2), nothing leaks.
        let spec = welch(
            &x,
            &WelchOptions {
                scaling_density: false,
                ..opts(fs, 128, Window::Boxcar)
            },
        )
        .expect("spectrum");
        assert!((spec.power[10] - amp * amp / 2.0).abs() < 1e-9);
        let rest: f64 = spec
            .power
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != 10)
            .map(|(_, p)| p)
            .sum();
        assert!(rest < 1e-20, "{rest}");
    }

    #[test]
    fn parseval_one_boxcar_segment() {
        // One segment, boxcar, no detrend: sum(P) * df = mean(x²) exactly (Parseval), odd and
        // even lengths (Nyquist bin undoubled only when even).
        for n in [64, 65] {
            let x = noise(n, 7);
            let psd = welch(
                &x,
                &WelchOptions {
                    noverlap: Some(0),
                    detrend: Detrend::None,
                    ..opts(50.0, n, Window::Boxcar)
                },
            )
            .expect("psd");
            assert_eq!(psd.segments, 1);
            assert_eq!(psd.power.len(), n / 2 + 1);
            let ms = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
            let total = psd.power.iter().sum::<f64>() * psd.bin_width();
            assert!((total - ms).abs() < 1e-12 * ms, "n {n}: {total} vs {ms}");
            // Two-sided: same total, no doubling.
            let two = welch(
                &x,
                &WelchOptions {
                    noverlap: Some(0),
                    detrend: Detrend::None,
                    onesided: false,
                    ..opts(50.0, n, Window::Boxcar)
                },
            )
            .expect("two-sided");
            assert_eq!(two.power.len(), n);
            let total2 = two.power.iter().sum::<f64>() * two.bin_width();
            assert!((total2 - ms).abs() < 1e-12 * ms);
            assert!(two.freqs[n - 1] < 0.0 && two.freqs[1] > 0.0);
        }
    }

    #[test]
    fn white_noise_density_integrates_to_its_variance_with_hann() {
        let x = noise(8192, 3);
        let psd = welch(&x, &opts(100.0, 256, Window::Hann)).expect("psd");
        let total = psd.power.iter().sum::<f64>() * psd.bin_width();
        let var = variance(&x);
        assert!((total / var - 1.0).abs() < 0.03, "{total} vs {var}");
        // Median with bias correction estimates the same level.
        let med = welch(
            &x,
            &WelchOptions {
                average_median: true,
                ..opts(100.0, 256, Window::Hann)
            },
        )
        .expect("median");
        let total_med = med.power.iter().sum::<f64>() * med.bin_width();
        assert!((total_med / var - 1.0).abs() < 0.1, "{total_med} vs {var}");
    }

    #[test]
    fn detrend_linear_removes_a_ramp_entirely() {
        let x: Vec<f64> = (0..300).map(|i| 2.0 + 0.1 * i as f64).collect();
        let lin = welch(
            &x,
            &WelchOptions {
                detrend: Detrend::Linear,
                ..opts(10.0, 64, Window::Hann)
            },
        )
        .expect("psd");
        assert!(lin.power.iter().all(|p| *p < 1e-20), "{:?}", lin.power);
        let cst = welch(&x, &opts(10.0, 64, Window::Hann)).expect("psd");
        assert!(cst.power[1] > 1e-3);
    }

    #[test]
    fn short_input_shortens_nperseg() {
        let x = noise(100, 1);
        let psd = welch(&x, &opts(10.0, 256, Window::Hann)).expect("psd");
        assert!(psd.shortened);
        assert_eq!((psd.nperseg, psd.noverlap, psd.segments), (100, 50, 1));
        assert_eq!(psd.freqs.len(), 51);
        assert_eq!(psd.freqs[50], 5.0);
        // An explicit overlap that no longer fits is an error, as in scipy.
        let e = welch(
            &x,
            &WelchOptions {
                noverlap: Some(128),
                ..opts(10.0, 256, Window::Hann)
            },
        );
        assert_eq!(
            e,
            Err(PsdError::NoverlapTooLarge {
                noverlap: 128,
                nperseg: 100
            })
        );
    }

    #[test]
    fn zero_padding_interpolates_the_same_total() {
        let x = noise(512, 9);
        let o = WelchOptions {
            nfft: Some(256),
            ..opts(20.0, 128, Window::Hann)
        };
        let psd = welch(&x, &o).expect("psd");
        assert_eq!(psd.power.len(), 129);
        let plain = welch(&x, &opts(20.0, 128, Window::Hann)).expect("psd");
        // Every other padded bin is a plain bin.
        for k in 0..plain.power.len() {
            assert!((psd.power[2 * k] - plain.power[k]).abs() < 1e-12 * plain.power[k].max(1e-3));
        }
    }

    #[test]
    fn median_bias_matches_scipy() {
        // scipy.signal._spectral_py._median_bias(n) for n = 1, 2, 3, 5.
        assert_eq!(median_bias(1), 1.0);
        assert_eq!(median_bias(2), 1.0);
        assert!((median_bias(3) - (1.0 + 1.0 / 3.0 - 0.5)).abs() < 1e-15);
        assert!((median_bias(5) - (1.0 + 1.0 / 3.0 - 0.5 + 0.2 - 0.25)).abs() < 1e-15);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), 2.5);
    }

    #[test]
    fn bad_options_are_errors() {
        let x = noise(64, 2);
        let base = opts(10.0, 32, Window::Hann);
        let e = |o: WelchOptions, x: &[f64]| welch(x, &o).expect_err("error");
        assert_eq!(
            e(WelchOptions { nperseg: 0, ..base }, &x),
            PsdError::NpersegZero
        );
        assert_eq!(
            e(
                WelchOptions {
                    noverlap: Some(32),
                    ..base
                },
                &x
            ),
            PsdError::NoverlapTooLarge {
                noverlap: 32,
                nperseg: 32
            }
        );
        assert_eq!(
            e(WelchOptions { fs: 0.0, ..base }, &x),
            PsdError::BadSamplingRate(0.0)
        );
        assert!(matches!(
            e(
                WelchOptions {
                    fs: f64::NAN,
                    ..base
                },
                &x
            ),
            PsdError::BadSamplingRate(_)
        ));
        assert_eq!(e(base, &[]), PsdError::EmptyInput);
        let mut y = x.clone();
        y[17] = f64::INFINITY;
        let err = e(base, &y);
        assert!(matches!(err, PsdError::NonFinite { index: 17, .. }));
        assert!(err.to_string().contains("17"));
        assert_eq!(
            e(
                WelchOptions {
                    nfft: Some(16),
                    ..base
                },
                &x
            ),
            PsdError::NfftTooSmall {
                nfft: 16,
                nperseg: 32
            }
        );
        assert!(matches!(
            e(
                WelchOptions {
                    window: Window::Tukey(f64::NAN),
                    ..base
                },
                &x
            ),
            PsdError::BadTukeyAlpha(_)
        ));
    }

    #[test]
    fn single_sample() {
        let psd = welch(&[2.0], &opts(1.0, 256, Window::Hann)).expect("psd");
        assert_eq!(psd.freqs, vec![0.0]);
        assert_eq!(psd.power, vec![0.0]);
        let raw = welch(
            &[2.0],
            &WelchOptions {
                detrend: Detrend::None,
                ..opts(1.0, 256, Window::Hann)
            },
        )
        .expect("psd");
        // w = [1], density: |2|² / (fs * 1) = 4.
        assert_eq!(raw.power, vec![4.0]);
    }
}
