//! What the cameras see above the horizon.

/// Day sky colour at the horizon (display values 0..1).
const DAY_HORIZON_RGB: [f32; 3] = [0.80, 0.85, 0.92];
/// Day sky colour at the zenith.
const DAY_ZENITH_RGB: [f32; 3] = [0.36, 0.55, 0.85];
/// Night sky colour (a faint city glow, any elevation).
const NIGHT_RGB: [f32; 3] = [0.030, 0.032, 0.050];
/// Effective clear-sky temperature at the horizon, day / night, degrees Celsius.
const HORIZON_TEMPERATURE_C: (f32, f32) = (12.0, 4.0);
/// Effective clear-sky temperature at the zenith, day / night, degrees Celsius.
const ZENITH_TEMPERATURE_C: (f32, f32) = (-25.0, -35.0);
/// Elevation (sine) over which the sky goes from horizon to zenith values.
const SKY_GRADIENT_SINE: f32 = 0.35;

/// Sky colour seen along a direction whose unit vector has vertical component `up` (> 0).
pub fn sky_rgb(up: f32, night: bool) -> [f32; 3] {
    if night {
        return NIGHT_RGB;
    }
    let t = (up / SKY_GRADIENT_SINE).clamp(0.0, 1.0).sqrt();
    std::array::from_fn(|i| DAY_HORIZON_RGB[i] + (DAY_ZENITH_RGB[i] - DAY_HORIZON_RGB[i]) * t)
}

/// Effective sky temperature along a direction with vertical component `up`, Celsius.
pub fn sky_temperature_c(up: f32, night: bool) -> f32 {
    let (h, z) = if night {
        (HORIZON_TEMPERATURE_C.1, ZENITH_TEMPERATURE_C.1)
    } else {
        (HORIZON_TEMPERATURE_C.0, ZENITH_TEMPERATURE_C.0)
    };
    let t = (up / SKY_GRADIENT_SINE).clamp(0.0, 1.0).sqrt();
    h + (z - h) * t
}
