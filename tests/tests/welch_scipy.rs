//! irispath's Welch PSD and band areas against SciPy itself (tests/peers/welch_check.py runs
//! scipy.signal.welch and scipy.integrate.trapezoid): every window, detrend, scaling and
//! average, on noise, chirps, sums of sinusoids, a ramp plus noise, an input shorter than nperseg,
//! lengths that are not a multiple of the step, an odd nperseg, zero padding and two-sided output.

use irispath_converters::labels::psd::{
    band_area, welch, Detrend, Integration, Psd, WelchOptions, Window,
};
use irispath_e2e::{python, repo};
use serde_json::{json, Value};
use std::f64::consts::PI;
use std::io::Write;
use std::process::{Command, Stdio};

/// The agreement the test requires (relative).
const TOLERANCE: f64 = 1e-6;
/// PSD values below this fraction of a case's largest value are rounding noise of the FFT (for
/// example the DC bin after a constant detrend with a boxcar): their error is measured relative
/// to this floor instead of to themselves.
const NOISE_FLOOR: f64 = 1e-12;
/// Bins above this fraction of their case's peak are reported separately (the ones that carry
/// the band areas).
const SIGNIFICANT: f64 = 1e-6;

/// splitmix64 uniforms and Box-Muller normals, seeded.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // (0, 1]: never 0, so the logarithm below is finite.
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }

    fn noise(&mut self, n: usize, sigma: f64) -> Vec<f64> {
        (0..n).map(|_| sigma * self.normal()).collect()
    }
}

/// One signal and the segmentation it is analysed with.
struct Signal {
    name: &'static str,
    x: Vec<f64>,
    fs: f64,
    nperseg: usize,
    noverlap: Option<usize>,
    nfft: Option<usize>,
    band: (f64, f64),
}

fn signals() -> Vec<Signal> {
    let mut rng = Rng(20240607);
    let t = |i: usize, fs: f64| i as f64 / fs;
    // Linear chirp 1 -> 80 Hz over the signal.
    let (n, fs) = (1537, 200.0);
    let dur = n as f64 / fs;
    let chirp: Vec<f64> = (0..n)
        .map(|i| {
            let s = t(i, fs);
            (2.0 * PI * (1.0 * s + (80.0 - 1.0) / (2.0 * dur) * s * s)).sin()
        })
        .collect();
    let sines: Vec<f64> = (0..1024)
        .map(|i| {
            let s = t(i, 50.0);
            4.0 + 2.0 * (2.0 * PI * 3.3 * s).sin()
                + 0.5 * (2.0 * PI * 7.77 * s + 0.4).sin()
                + (2.0 * PI * 12.5 * s).cos()
        })
        .collect();
    let ramp: Vec<f64> = rng
        .noise(900, 0.3)
        .into_iter()
        .enumerate()
        .map(|(i, e)| 10.0 + 0.05 * i as f64 + e)
        .collect();
    let padded: Vec<f64> = rng
        .noise(700, 1.0)
        .into_iter()
        .enumerate()
        .map(|(i, e)| e + (2.0 * PI * 4.0 * t(i, 30.0)).sin())
        .collect();
    vec![
        // 2000 is not a multiple of the step 128 (the tail is left out, as scipy does).
        Signal {
            name: "white noise",
            x: rng.noise(2000, 1.5),
            fs: 100.0,
            nperseg: 256,
            noverlap: None,
            nfft: None,
            band: (5.0, 30.0),
        },
        Signal {
            name: "chirp",
            x: chirp,
            fs,
            nperseg: 128,
            noverlap: Some(96),
            nfft: None,
            band: (10.0, 60.0),
        },
        // Odd nperseg: no Nyquist bin; the whole band.
        Signal {
            name: "sum of sinusoids",
            x: sines,
            fs: 50.0,
            nperseg: 255,
            noverlap: Some(100),
            nfft: None,
            band: (0.0, 25.0),
        },
        // Up to Nyquist, no overlap.
        Signal {
            name: "ramp + noise",
            x: ramp,
            fs: 100.0,
            nperseg: 200,
            noverlap: Some(0),
            nfft: None,
            band: (1.0, 50.0),
        },
        // Shorter than nperseg: scipy uses nperseg = 100 (one segment, so median = mean).
        Signal {
            name: "short noise",
            x: rng.noise(100, 0.7),
            fs: 10.0,
            nperseg: 256,
            noverlap: None,
            nfft: None,
            band: (0.5, 2.0),
        },
        Signal {
            name: "zero-padded",
            x: padded,
            fs: 30.0,
            nperseg: 100,
            noverlap: Some(30),
            nfft: Some(128),
            band: (2.0, 7.3),
        },
    ]
}

/// A window and how the peer names it.
fn windows() -> Vec<(Window, Value)> {
    let mut w: Vec<(Window, Value)> = [
        "hann", "hamming", "blackman", "boxcar", "bartlett", "flattop", "tukey",
    ]
    .iter()
    .map(|n| (Window::parse(n).expect("supported"), json!(n)))
    .collect();
    w.push((Window::Tukey(0.25), json!(["tukey", 0.25])));
    w
}

struct Case {
    label: String,
    signal: usize,
    opts: WelchOptions,
}

fn cases(signals: &[Signal]) -> Vec<Case> {
    let mut out = Vec::new();
    for (si, s) in signals.iter().enumerate() {
        for (window, _) in windows() {
            for detrend in [Detrend::Constant, Detrend::Linear, Detrend::None] {
                for scaling_density in [true, false] {
                    for average_median in [false, true] {
                        let opts = WelchOptions {
                            fs: s.fs,
                            nperseg: s.nperseg,
                            noverlap: s.noverlap,
                            nfft: s.nfft,
                            window,
                            detrend,
                            scaling_density,
                            onesided: true,
                            average_median,
                        };
                        out.push(Case {
                            label: format!(
                                "{} / {window:?} / {} / {} / {}",
                                s.name,
                                detrend.name(),
                                if scaling_density {
                                    "density"
                                } else {
                                    "spectrum"
                                },
                                if average_median { "median" } else { "mean" }
                            ),
                            signal: si,
                            opts,
                        });
                    }
                }
            }
        }
    }
    // Two-sided output (fftfreq order) on an even and an odd nperseg.
    for si in [0, 2] {
        let s = &signals[si];
        for window in [Window::Hann, Window::Boxcar] {
            out.push(Case {
                label: format!("{} / {window:?} / two-sided", s.name),
                signal: si,
                opts: WelchOptions {
                    noverlap: s.noverlap,
                    window,
                    onesided: false,
                    ..WelchOptions::new(s.fs, s.nperseg)
                },
            });
        }
    }
    out
}

fn request(s: &Signal, c: &Case, window: &Value) -> Value {
    let o = &c.opts;
    json!({
        "x": s.x,
        "fs": o.fs,
        "nperseg": o.nperseg,
        "noverlap": o.noverlap,
        "nfft": o.nfft,
        "window": window,
        "detrend": o.detrend.name(),
        "scaling": if o.scaling_density { "density" } else { "spectrum" },
        "average": if o.average_median { "median" } else { "mean" },
        "onesided": o.onesided,
        "band": [s.band.0, s.band.1],
    })
}

fn peer_name(w: Window) -> Value {
    windows()
        .into_iter()
        .find(|(v, _)| *v == w)
        .map(|(_, n)| n)
        .expect("a window of the list")
}

fn run_peer(input: &Value) -> Value {
    let script = repo().join("tests/peers/welch_check.py");
    let mut child = Command::new(python())
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {} with {}: {e}",
                script.display(),
                python().display()
            )
        });
    {
        let mut stdin = child.stdin.take().expect("stdin");
        let text = serde_json::to_vec(input).expect("json");
        stdin.write_all(&text).expect("write to the peer");
    }
    let out = child.wait_with_output().expect("peer output");
    assert!(
        out.status.success(),
        "welch_check.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("peer JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|f| f.as_f64().expect("number"))
        .collect()
}

fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor).max(f64::MIN_POSITIVE)
}

#[test]
fn psd_welch_and_band_areas_match_scipy() {
    let signals = signals();
    let cases = cases(&signals);
    let input: Vec<Value> = cases
        .iter()
        .map(|c| request(&signals[c.signal], c, &peer_name(c.opts.window)))
        .collect();
    let answers = run_peer(&Value::Array(input));
    let answers = answers.as_array().expect("a list of answers");
    assert_eq!(answers.len(), cases.len());

    let (mut worst_power, mut worst_power_at) = (0.0f64, String::new());
    let (mut worst_band, mut worst_band_at) = (0.0f64, String::new());
    let (mut worst_freq, mut below_floor, mut bins) = (0.0f64, 0usize, 0usize);
    let (mut worst_significant, mut worst_significant_at) = (0.0f64, String::new());
    for (c, want) in cases.iter().zip(answers) {
        let s = &signals[c.signal];
        let psd: Psd = welch(&s.x, &c.opts).unwrap_or_else(|e| panic!("{}: {e}", c.label));
        assert_eq!(psd.shortened, s.x.len() < s.nperseg, "{}", c.label);
        let (wf, wp) = (floats(&want["freqs"]), floats(&want["power"]));
        assert_eq!(psd.freqs.len(), wf.len(), "{}: bins", c.label);
        for (a, b) in psd.freqs.iter().zip(&wf) {
            worst_freq = worst_freq.max(rel(*a, *b, f64::MIN_POSITIVE));
        }
        let peak = wp.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let floor = NOISE_FLOOR * peak;
        for (k, (a, b)) in psd.power.iter().zip(&wp).enumerate() {
            bins += 1;
            if b.abs() < floor {
                below_floor += 1;
            }
            let e = rel(*a, *b, floor);
            if b.abs() >= SIGNIFICANT * peak && e > worst_significant {
                worst_significant = e;
                worst_significant_at = format!("{} bin {k}: {a} vs scipy {b}", c.label);
            }
            if e > worst_power {
                worst_power = e;
                worst_power_at = format!("{} bin {k}: {a} vs scipy {b}", c.label);
            }
        }
        if !c.opts.onesided {
            continue;
        }
        for (how, key) in [
            (Integration::Trapezoid, "band_trapezoid"),
            (Integration::Rectangle, "band_rectangle"),
        ] {
            let a = band_area(&psd, s.band.0, s.band.1, how)
                .unwrap_or_else(|e| panic!("{} {key}: {e}", c.label));
            let b = want[key].as_f64().expect("area");
            let e = rel(a, b, f64::MIN_POSITIVE);
            if e > worst_band {
                worst_band = e;
                worst_band_at = format!("{} {key}: {a} vs scipy {b}", c.label);
            }
        }
    }
    println!(
        "{} cases, {bins} bins ({below_floor} below {NOISE_FLOOR:e} x peak): max relative error \
         power {worst_power:e} ({worst_power_at}), power above {SIGNIFICANT:e} x peak \
         {worst_significant:e} ({worst_significant_at}), band {worst_band:e} ({worst_band_at}), freqs {worst_freq:e}",
        cases.len()
    );
    assert!(worst_freq < TOLERANCE, "freqs differ by {worst_freq:e}");
    assert!(
        worst_power < TOLERANCE,
        "PSD differs by {worst_power:e}: {worst_power_at}"
    );
    assert!(
        worst_band < TOLERANCE,
        "band area differs by {worst_band:e}: {worst_band_at}"
    );
}
