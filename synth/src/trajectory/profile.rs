//! Analytic speed and heading profiles of the route, drawn from the seed.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Mean speed of the route, m/s.
const MEAN_SPEED: f64 = 1.75;
/// Speed oscillations: (amplitude m/s, period s).
const SPEED_TERMS: [(f64, f64); 2] = [(0.70, 13.0), (0.25, 5.7)];
/// First slow-down centre, seconds after the start.
const SLOW_DOWN_FIRST_S: f64 = 2.5;
/// Time between slow-downs, seconds.
const SLOW_DOWN_PERIOD_S: f64 = 15.0;
/// Gaussian width of a slow-down, seconds.
const SLOW_DOWN_SIGMA_S: f64 = 0.6;
/// How far a slow-down pulls the speed towards the floor speed (0..1).
const SLOW_DOWN_DEPTH: f64 = 0.95;
/// Speed a full slow-down would reach, m/s.
const SLOW_DOWN_FLOOR: f64 = 0.5;
/// Period of the large loop the route drives, seconds (keeps long runs in a bounded area).
const LOOP_PERIOD_S: f64 = 120.0;
/// Heading meanders: (amplitude rad, period s).
const YAW_TERMS: [(f64, f64); 2] = [(0.35, 11.0), (0.12, 4.3)];

/// One sinusoid `amplitude * sin(TAU * t / period + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sinusoid {
    /// Amplitude.
    pub amplitude: f64,
    /// Period, seconds.
    pub period_s: f64,
    /// Phase, radians.
    pub phase: f64,
}

impl Sinusoid {
    fn omega(&self) -> f64 {
        TAU / self.period_s
    }
    fn value(&self, t: f64) -> f64 {
        self.amplitude * (self.omega() * t + self.phase).sin()
    }
    fn rate(&self, t: f64) -> f64 {
        self.amplitude * self.omega() * (self.omega() * t + self.phase).cos()
    }
    fn accel(&self, t: f64) -> f64 {
        -self.amplitude * self.omega().powi(2) * (self.omega() * t + self.phase).sin()
    }
}

/// Speed and heading of the route as functions of time since the run start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteProfile {
    /// Mean of the undisturbed speed, m/s.
    pub mean_speed: f64,
    /// Speed oscillations.
    pub speed_terms: Vec<Sinusoid>,
    /// First slow-down centre, s.
    pub slow_down_first_s: f64,
    /// Slow-down period, s.
    pub slow_down_period_s: f64,
    /// Slow-down Gaussian width, s.
    pub slow_down_sigma_s: f64,
    /// Slow-down depth (0..1).
    pub slow_down_depth: f64,
    /// Slow-down floor speed, m/s.
    pub slow_down_floor: f64,
    /// Heading at the start, radians CCW from east.
    pub initial_yaw: f64,
    /// Steady turn rate of the big loop, rad/s.
    pub loop_rate: f64,
    /// Heading meanders.
    pub yaw_terms: Vec<Sinusoid>,
}

impl RouteProfile {
    /// The profile of `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7247_u64.rotate_left(48));
        let terms = |spec: &[(f64, f64)], rng: &mut ChaCha8Rng| -> Vec<Sinusoid> {
            spec.iter()
                .map(|&(amplitude, period_s)| Sinusoid {
                    amplitude,
                    period_s,
                    phase: rng.random_range(0.0..TAU),
                })
                .collect()
        };
        let speed_terms = terms(&SPEED_TERMS, &mut rng);
        let yaw_terms = terms(&YAW_TERMS, &mut rng);
        let initial_yaw = rng.random_range(0.0..TAU);
        let loop_sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
        Self {
            mean_speed: MEAN_SPEED,
            speed_terms,
            slow_down_first_s: SLOW_DOWN_FIRST_S,
            slow_down_period_s: SLOW_DOWN_PERIOD_S,
            slow_down_sigma_s: SLOW_DOWN_SIGMA_S,
            slow_down_depth: SLOW_DOWN_DEPTH,
            slow_down_floor: SLOW_DOWN_FLOOR,
            initial_yaw,
            loop_rate: loop_sign * TAU / LOOP_PERIOD_S,
            yaw_terms,
        }
    }

    /// Slow-down pull g(t) in 0..depth and its time derivative.
    fn slow_down(&self, t: f64) -> (f64, f64) {
        let k = ((t - self.slow_down_first_s) / self.slow_down_period_s)
            .round()
            .max(0.0);
        let c = self.slow_down_first_s + k * self.slow_down_period_s;
        let s2 = self.slow_down_sigma_s * self.slow_down_sigma_s;
        let g = self.slow_down_depth * (-(t - c).powi(2) / (2.0 * s2)).exp();
        (g, -g * (t - c) / s2)
    }

    /// Speed (m/s) and its derivative (m/s^2) at `t` seconds after the start.
    pub fn speed(&self, t: f64) -> (f64, f64) {
        let base = self.mean_speed + self.speed_terms.iter().map(|s| s.value(t)).sum::<f64>();
        let base_rate: f64 = self.speed_terms.iter().map(|s| s.rate(t)).sum();
        let (g, dg) = self.slow_down(t);
        (
            base * (1.0 - g) + self.slow_down_floor * g,
            base_rate * (1.0 - g) + (self.slow_down_floor - base) * dg,
        )
    }

    /// Heading (rad), yaw rate (rad/s) and yaw acceleration (rad/s^2) at `t`.
    pub fn yaw(&self, t: f64) -> (f64, f64, f64) {
        let sum =
            |f: fn(&Sinusoid, f64) -> f64| self.yaw_terms.iter().map(|s| f(s, t)).sum::<f64>();
        (
            self.initial_yaw + self.loop_rate * t + sum(Sinusoid::value),
            self.loop_rate + sum(Sinusoid::rate),
            sum(Sinusoid::accel),
        )
    }
}
