//! The two cameras in the lab: a noise-free rendering once (the rig stands still), then each
//! frame as that rendering plus fresh sensor noise.
//!
//! RGB: Lambert shading under a ceiling lamp plus ambient light, 2x2 supersampling, lens
//! vignetting, the plumb_bob distortion of the camera model, read noise. Thermal: emitted
//! temperature with an emissivity fall-off at grazing angles, optics blur, column and row
//! fixed pattern, a smooth narcissus offset and temporal noise.

use super::geometry::Hit;
use super::layout::{ambient_c, LabLayout};
use crate::data::ImageData;
use crate::noise::{gaussian, gaussian_fast, hash3, mix64, round_i32};
use crate::rig::{CameraModel, BASE_HEIGHT_M};
use crate::sensors::camera::{IR_COUNTS_AT_REFERENCE, IR_COUNTS_PER_K, IR_REFERENCE_C};
use nalgebra::{Isometry3, Point3, Vector3};
use rayon::prelude::*;

/// Ambient share of the RGB lighting.
const AMBIENT_LIGHT: f64 = 0.3;
/// Lamp share of the RGB lighting (at 2.5 m).
const LAMP_LIGHT: f64 = 0.9;
/// Exposure: radiance 1 maps to this many digital numbers.
const RGB_FULL_SCALE: f64 = 235.0;
/// RGB read noise, digital numbers (1 sigma).
const RGB_NOISE_DN: f64 = 3.0;
/// Vignetting: brightness falls by this fraction at the normalised radius 1.
const VIGNETTING: f64 = 0.3;
/// Subsamples per side of each pixel.
const SUPERSAMPLE: usize = 2;
/// Temporal noise of the thermal camera, kelvin (NETD).
const IR_NOISE_K: f64 = 0.07;
/// Column fixed pattern, kelvin.
const IR_COLUMN_FPN_K: f64 = 0.12;
/// Row fixed pattern, kelvin.
const IR_ROW_FPN_K: f64 = 0.05;
/// Narcissus: the image centre reads this much warmer than the corners, kelvin.
const IR_NARCISSUS_K: f64 = 0.6;
/// Emissivity lost at grazing incidence (scaled by (1 - cos)^2).
const IR_GRAZING_LOSS: f64 = 0.35;

/// Which lab camera.
#[derive(Clone, Copy, Debug)]
pub enum LabCamera {
    /// Visible light, rgb8.
    Rgb,
    /// Thermal, mono16.
    Ir,
}

fn camera_ray(
    model: &CameraModel,
    pose: &Isometry3<f64>,
    u: f64,
    v: f64,
) -> (Point3<f64>, Vector3<f64>) {
    let ray = model.ray(u, v).normalize();
    (Point3::from(pose.translation.vector), pose.rotation * ray)
}

fn rgb_radiance(layout: &LabLayout, hit: &Hit) -> [f64; 3] {
    let look = layout.appearance(hit.surface);
    let albedo = look.albedo(hit.face_uv.0, hit.face_uv.1);
    let to_lamp = layout.light - hit.point;
    let d2 = to_lamp.norm_squared().max(0.25);
    let lambert = (hit.normal.dot(&to_lamp) / d2.sqrt()).max(0.0);
    let light = AMBIENT_LIGHT + LAMP_LIGHT * lambert * 6.25 / d2.max(1.0);
    albedo.map(|a| a * light)
}

fn temperature(layout: &LabLayout, hit: &Hit, dir: &Vector3<f64>) -> f64 {
    let look = layout.appearance(hit.surface);
    let height = hit.point.z + BASE_HEIGHT_M;
    let t = look.temperature_c(hit.face_uv.0, hit.face_uv.1, height);
    let cos = (-hit.normal.dot(dir)).clamp(0.0, 1.0);
    let emissivity = 1.0 - IR_GRAZING_LOSS * (1.0 - cos).powi(2);
    ambient_c() + (t - ambient_c()) * emissivity
}

/// Noise-free rendering: per pixel RGB radiance (3 values) or temperature (1 value).
pub fn render_clean(
    layout: &LabLayout,
    model: &CameraModel,
    pose: &Isometry3<f64>,
    camera: LabCamera,
) -> Vec<f64> {
    let (w, h) = (model.width as usize, model.height as usize);
    let channels = match camera {
        LabCamera::Rgb => 3,
        LabCamera::Ir => 1,
    };
    let mut out = vec![0.0; w * h * channels];
    let n = (SUPERSAMPLE * SUPERSAMPLE) as f64;
    out.par_chunks_mut(w * channels)
        .enumerate()
        .for_each(|(v, row)| {
            for u in 0..w {
                let mut acc = [0.0; 3];
                for s in 0..SUPERSAMPLE * SUPERSAMPLE {
                    let du = ((s % SUPERSAMPLE) as f64 + 0.5) / SUPERSAMPLE as f64 - 0.5;
                    let dv = ((s / SUPERSAMPLE) as f64 + 0.5) / SUPERSAMPLE as f64 - 0.5;
                    let (o, d) = camera_ray(model, pose, u as f64 + du, v as f64 + dv);
                    let Some(hit) = layout.scene.cast(&o, &d) else {
                        continue;
                    };
                    match camera {
                        LabCamera::Rgb => {
                            let r = rgb_radiance(layout, &hit);
                            for c in 0..3 {
                                acc[c] += r[c] / n;
                            }
                        }
                        LabCamera::Ir => acc[0] += temperature(layout, &hit, &d) / n,
                    }
                }
                row[u * channels..(u + 1) * channels].copy_from_slice(&acc[..channels]);
            }
        });
    if matches!(camera, LabCamera::Ir) {
        out = blur3(&out, w, h);
    }
    out
}

/// 3x3 binomial blur (thermal optics), edges clamped.
fn blur3(src: &[f64], w: usize, h: usize) -> Vec<f64> {
    const K: [f64; 3] = [0.25, 0.5, 0.25];
    let at = |x: isize, y: isize| {
        let x = x.clamp(0, w as isize - 1) as usize;
        let y = y.clamp(0, h as isize - 1) as usize;
        src[y * w + x]
    };
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (j, kj) in K.iter().enumerate() {
                for (i, ki) in K.iter().enumerate() {
                    s += kj * ki * at(x as isize + i as isize - 1, y as isize + j as isize - 1);
                }
            }
            out[y * w + x] = s;
        }
    }
    out
}

fn normalised_radius2(model: &CameraModel, u: usize, v: usize) -> f64 {
    let x = (u as f64 - model.cx) / (f64::from(model.width) / 2.0);
    let y = (v as f64 - model.cy) / (f64::from(model.width) / 2.0);
    x * x + y * y
}

/// One RGB frame: the clean radiance, vignetted, with read noise drawn from `noise_seed`.
pub fn rgb_frame(clean: &[f64], model: &CameraModel, noise_seed: u64) -> ImageData {
    let (w, h) = (model.width as usize, model.height as usize);
    let mut data = vec![0u8; w * h * 3];
    data.par_chunks_mut(w * 3).enumerate().for_each(|(v, row)| {
        for u in 0..w {
            let vig = 1.0 - VIGNETTING * normalised_radius2(model, u, v).min(1.5);
            let n = mix64(noise_seed ^ (v * w + u) as u64);
            for c in 0..3 {
                let dn = clean[(v * w + u) * 3 + c] * vig * RGB_FULL_SCALE
                    + RGB_NOISE_DN * f64::from(gaussian_fast(n.rotate_left(21 * c as u32)));
                row[u * 3 + c] = round_i32(dn as f32).clamp(0, 255) as u8;
            }
        }
    });
    ImageData {
        frame_id: model.frame_id.clone(),
        width: model.width,
        height: model.height,
        encoding: "rgb8",
        step: model.width * 3,
        data,
    }
}

/// One thermal frame: the clean temperatures plus the fixed pattern of `fpn_seed` and
/// temporal noise of `noise_seed`, as raw counts.
pub fn ir_frame(clean: &[f64], model: &CameraModel, fpn_seed: u64, noise_seed: u64) -> ImageData {
    let (w, h) = (model.width as usize, model.height as usize);
    let columns: Vec<f64> = (0..w)
        .map(|u| IR_COLUMN_FPN_K * gaussian(hash3(fpn_seed, u as u64, 1)))
        .collect();
    let rows: Vec<f64> = (0..h)
        .map(|v| IR_ROW_FPN_K * gaussian(hash3(fpn_seed, v as u64, 2)))
        .collect();
    let mut data = vec![0u8; w * h * 2];
    data.par_chunks_mut(w * 2).enumerate().for_each(|(v, row)| {
        for u in 0..w {
            let narcissus = IR_NARCISSUS_K * (1.0 - normalised_radius2(model, u, v).min(1.5));
            let noise =
                IR_NOISE_K * f64::from(gaussian_fast(mix64(noise_seed ^ (v * w + u) as u64)));
            let t = clean[v * w + u] + columns[u] + rows[v] + narcissus + noise;
            let counts = f64::from(IR_COUNTS_AT_REFERENCE)
                + f64::from(IR_COUNTS_PER_K) * (t - f64::from(IR_REFERENCE_C));
            let c = round_i32(counts as f32).clamp(0, 65535) as u16;
            row[2 * u..2 * u + 2].copy_from_slice(&c.to_le_bytes());
        }
    });
    ImageData {
        frame_id: model.frame_id.clone(),
        width: model.width,
        height: model.height,
        encoding: "mono16",
        step: model.width * 2,
        data,
    }
}
