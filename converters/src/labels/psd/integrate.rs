//! The area under a one-sided PSD between two frequencies.

use super::{Psd, PsdError};

/// A bin within this many bin widths of a band edge counts as inside, so that the rounding of
/// `k * fs / nfft` does not decide whether the edge bin (e.g. Nyquist) belongs to the band.
pub const BAND_EDGE_TOLERANCE: f64 = 1e-9;

/// How [`band_area`] integrates over the bins inside the band.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integration {
    /// `scipy.integrate.trapezoid(power[band], freqs[band])`: the piecewise-linear area between
    /// the first and the last bin inside the band (0 for a single bin).
    Trapezoid,
    /// `sum(power[band]) * df`: every bin stands for a strip one bin wide.
    Rectangle,
}

/// The area of `psd` over the bins whose frequency lies in `[lo_hz, hi_hz]` (inclusive, with
/// [`BAND_EDGE_TOLERANCE`]). For density scaling over the whole band `[0, fs/2]`, the rectangle
/// rule gives the signal's mean square (after detrending and windowing, averaged over segments).
///
/// Errors: `0 <= lo <= hi <= fs/2` not satisfied or not finite; no bin inside the band; a
/// two-sided or inconsistent [`Psd`].
pub fn band_area(psd: &Psd, lo_hz: f64, hi_hz: f64, how: Integration) -> Result<f64, PsdError> {
    if !psd.onesided {
        return Err(PsdError::TwoSided);
    }
    if psd.freqs.len() != psd.power.len() {
        return Err(PsdError::MalformedPsd("freqs and power differ in length"));
    }
    if psd.freqs.is_empty() {
        return Err(PsdError::MalformedPsd("no bins"));
    }
    if !(psd.fs.is_finite() && psd.fs > 0.0) || psd.nfft == 0 {
        return Err(PsdError::MalformedPsd("fs or nfft not positive"));
    }
    let nyquist = psd.fs / 2.0;
    let in_range = |f: f64| f.is_finite() && (0.0..=nyquist).contains(&f);
    if !(in_range(lo_hz) && in_range(hi_hz) && lo_hz <= hi_hz) {
        return Err(PsdError::BadBand {
            lo: lo_hz,
            hi: hi_hz,
            nyquist,
        });
    }
    let df = psd.bin_width();
    let eps = BAND_EDGE_TOLERANCE * df;
    let inside = |f: f64| f >= lo_hz - eps && f <= hi_hz + eps;
    // One-sided frequencies ascend, so the band is one run of bins.
    let first = psd.freqs.iter().position(|&f| inside(f));
    let last = psd.freqs.iter().rposition(|&f| inside(f));
    let (first, last) = match (first, last) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            return Err(PsdError::EmptyBand {
                lo: lo_hz,
                hi: hi_hz,
                bin_width: df,
            })
        }
    };
    let f = &psd.freqs[first..=last];
    let p = &psd.power[first..=last];
    let area = match how {
        // scipy.integrate.trapezoid: sum(d * (y[1:] + y[:-1]) / 2.0), d = diff(x).
        Integration::Trapezoid => f
            .windows(2)
            .zip(p.windows(2))
            .map(|(fw, pw)| (fw[1] - fw[0]) * (pw[1] + pw[0]) / 2.0)
            .sum(),
        Integration::Rectangle => p.iter().sum::<f64>() * df,
    };
    Ok(area)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn psd(power: Vec<f64>, fs: f64) -> Psd {
        let nfft = 2 * (power.len() - 1);
        let df = fs / nfft as f64;
        Psd {
            freqs: (0..power.len()).map(|k| k as f64 * df).collect(),
            power,
            fs,
            nperseg: nfft,
            noverlap: 0,
            nfft,
            segments: 1,
            shortened: false,
            onesided: true,
        }
    }

    #[test]
    fn areas_by_hand() {
        // fs 8, nfft 8: bins at 0, 1, 2, 3, 4 Hz.
        let p = psd(vec![1.0, 2.0, 3.0, 4.0, 5.0], 8.0);
        let t = |lo, hi| band_area(&p, lo, hi, Integration::Trapezoid).expect("area");
        let r = |lo, hi| band_area(&p, lo, hi, Integration::Rectangle).expect("area");
        assert_eq!(t(0.0, 4.0), 12.0);
        assert_eq!(r(0.0, 4.0), 15.0);
        // Bins 1..=3 (edges inclusive): trapezoid 2.5 + 3.5, rectangle 9.
        assert_eq!(t(1.0, 3.0), 6.0);
        assert_eq!(r(1.0, 3.0), 9.0);
        // Bins 2 and 3 only.
        assert_eq!(t(1.5, 3.2), 3.5);
        // A single bin: no trapezoid area, one strip.
        assert_eq!(t(2.0, 2.0), 0.0);
        assert_eq!(r(2.0, 2.0), 3.0);
    }

    #[test]
    fn bad_bands() {
        let p = psd(vec![1.0, 2.0, 3.0], 4.0);
        for (lo, hi) in [(-0.1, 1.0), (0.0, 2.5), (1.5, 1.0), (f64::NAN, 1.0)] {
            assert!(
                matches!(
                    band_area(&p, lo, hi, Integration::Trapezoid),
                    Err(PsdError::BadBand { .. })
                ),
                "{lo} {hi}"
            );
        }
        assert!(matches!(
            band_area(&p, 0.2, 0.8, Integration::Rectangle),
            Err(PsdError::EmptyBand { .. })
        ));
        let two = Psd {
            onesided: false,
            ..p.clone()
        };
        assert_eq!(
            band_area(&two, 0.0, 1.0, Integration::Rectangle),
            Err(PsdError::TwoSided)
        );
        let bad = Psd {
            power: vec![1.0],
            ..p
        };
        assert!(matches!(
            band_area(&bad, 0.0, 1.0, Integration::Rectangle),
            Err(PsdError::MalformedPsd(_))
        ));
    }
}
