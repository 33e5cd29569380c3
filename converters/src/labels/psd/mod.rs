//! Power spectral density by Welch's method, matching `scipy.signal.welch` (SciPy 1.17), and the
//! area under it between two frequencies: the traversability pseudo-label is that area for the
//! vertical acceleration over a window, divided by (speed + 10).
//!
//! - [`Window`]: the tapers of `scipy.signal.get_window` that make sense here, periodic
//!   (`fftbins=True`, what `welch` uses).
//! - [`Detrend`]: what is removed from every segment before it is windowed.
//! - [`welch`]: segments, per-segment detrend, window, FFT, one- or two-sided periodograms,
//!   density or spectrum scaling, mean or bias-corrected median over the segments.
//! - [`band_area`]: trapezoid or rectangle rule over the bins inside a band.
//!
//! The peer test `tests/tests/welch_scipy.rs` checks every combination against SciPy itself
//! (`tests/peers/welch_check.py`).

mod detrend;
mod integrate;
mod welch;
mod window;

pub use detrend::Detrend;
pub use integrate::{band_area, Integration, BAND_EDGE_TOLERANCE};
pub use welch::{welch, Psd, WelchOptions, DEFAULT_NPERSEG};
pub use window::{Window, DEFAULT_TUKEY_ALPHA, SUPPORTED_WINDOWS};

/// What is wrong with the options, the input or a band.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PsdError {
    /// `nperseg` was 0.
    #[error("nperseg must be at least 1")]
    NpersegZero,
    /// `noverlap` is not smaller than the segment length actually used.
    #[error("noverlap = {noverlap} must be less than nperseg = {nperseg}")]
    NoverlapTooLarge {
        /// The requested overlap.
        noverlap: usize,
        /// The segment length used (the input length when the input is shorter than nperseg).
        nperseg: usize,
    },
    /// `nfft` is smaller than the segment length actually used.
    #[error("nfft = {nfft} must be at least nperseg = {nperseg}")]
    NfftTooSmall {
        /// The requested FFT length.
        nfft: usize,
        /// The segment length used.
        nperseg: usize,
    },
    /// The sampling rate is not a finite positive number.
    #[error("sampling rate fs = {0} must be finite and > 0")]
    BadSamplingRate(f64),
    /// The input has no samples.
    #[error("the input signal is empty")]
    EmptyInput,
    /// A sample is NaN or infinite.
    #[error("input sample {index} is not finite ({value})")]
    NonFinite {
        /// Index of the first non-finite sample.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A window name that [`Window::parse`] does not know.
    #[error("unknown window {name:?}; supported: {supported}")]
    UnknownWindow {
        /// The name given.
        name: String,
        /// The supported names, comma-separated.
        supported: &'static str,
    },
    /// A Tukey window's alpha is not finite.
    #[error("the Tukey window's alpha = {0} must be finite")]
    BadTukeyAlpha(f64),
    /// The band is not inside [0, fs/2], is not finite, or has lo > hi.
    #[error("band [{lo}, {hi}] Hz must satisfy 0 <= lo <= hi <= fs/2 = {nyquist}")]
    BadBand {
        /// Lower edge (Hz).
        lo: f64,
        /// Upper edge (Hz).
        hi: f64,
        /// Half the sampling rate (Hz).
        nyquist: f64,
    },
    /// No frequency bin lies inside the band (it is narrower than the bin spacing).
    #[error("no PSD bin lies in [{lo}, {hi}] Hz (bin spacing {bin_width} Hz)")]
    EmptyBand {
        /// Lower edge (Hz).
        lo: f64,
        /// Upper edge (Hz).
        hi: f64,
        /// Spacing of the PSD bins (Hz).
        bin_width: f64,
    },
    /// [`band_area`] was given a two-sided PSD (its frequencies are not ascending).
    #[error("band_area needs a one-sided PSD (welch with onesided = true)")]
    TwoSided,
    /// A [`Psd`] whose fields disagree (built by hand).
    #[error("malformed PSD: {0}")]
    MalformedPsd(&'static str),
}
