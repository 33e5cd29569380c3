//! RGB and thermal cameras: every pixel's ray (undistorted once per camera through the
//! plumb_bob model) is cast onto the ground plane and the area-averaged texture is sampled.

use nalgebra::Isometry3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::data::ImageData;
use crate::noise::{gaussian, gaussian_fast, hash3, mix64, round_i32, uniform_bits};
use crate::rig::CameraModel;
use crate::world::{sky_rgb, sky_temperature_c, SurfaceCursor, World};

/// Day exposure: display value = albedo * exposure * 255.
const DAY_EXPOSURE: f32 = 1.15;
/// Night exposure (no lights: the scene is lit by the sky glow only).
const NIGHT_EXPOSURE: f32 = 0.07;
/// Dark level added at night, DN.
const NIGHT_DARK_LEVEL: f32 = 2.0;
/// RGB read noise (1 sigma), DN, day / night (night gain is higher).
const RGB_NOISE_DN: (f32, f32) = (1.2, 2.5);
/// Footprint multiplier of the thermal optics (softer than the RGB lens).
const IR_BLUR: f32 = 1.5;
/// Raw counts of the Hadron at [`IR_REFERENCE_C`].
pub const IR_COUNTS_AT_REFERENCE: f32 = 24_000.0;
/// Temperature at which the raw output is [`IR_COUNTS_AT_REFERENCE`], Celsius.
pub const IR_REFERENCE_C: f32 = 25.0;
/// Raw counts per kelvin (linear radiometric response).
pub const IR_COUNTS_PER_K: f32 = 120.0;
/// Temporal noise (1 sigma), counts (NETD about 50 mK).
pub const IR_NOISE_COUNTS: f32 = 6.0;
/// Column fixed-pattern noise (1 sigma), counts.
pub const IR_COLUMN_FPN_COUNTS: f64 = 4.0;
/// Sky class value in a [`ClassImage`].
pub const SKY_CLASS: u8 = 255;
/// Rays closer to horizontal than this (vertical component of the (x, y, 1) ray) count as sky.
const HORIZON_EPS: f32 = 1e-6;

/// Per-pixel normalised rays (x, y) with z = 1 in the optical frame.
#[derive(Clone)]
pub(crate) struct RayTable {
    width: usize,
    rays: Vec<[f32; 2]>,
}

impl std::fmt::Debug for RayTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RayTable")
            .field("width", &self.width)
            .field("pixels", &self.rays.len())
            .finish_non_exhaustive()
    }
}

impl RayTable {
    /// Undistorts every pixel centre of `model`.
    ///
    /// Sequential on purpose: the table is built inside a `OnceLock` on first use, and a
    /// rayon thread waiting in a parallel loop there could steal another render that waits on
    /// the same lock (a deadlock). It costs a fraction of a second, once per camera.
    pub fn new(model: &CameraModel) -> Self {
        let (w, h) = (model.width as usize, model.height as usize);
        let mut rays = vec![[0.0f32; 2]; w * h];
        for (v, row) in rays.chunks_mut(w.max(1)).enumerate() {
            for (u, r) in row.iter_mut().enumerate() {
                let ray = model.ray(u as f64, v as f64);
                *r = [ray.x as f32, ray.y as f32];
            }
        }
        Self { width: w, rays }
    }
}

/// What a pixel's ray meets.
enum Hit {
    /// Sky, with the unit ray's vertical component.
    Sky(f32),
    /// Ground at (x, y) with a footprint in metres.
    Ground(f32, f32, f32),
}

/// A camera posed in the world for one frame.
struct Caster<'a> {
    rays: &'a RayTable,
    rot: [[f32; 3]; 3],
    centre: [f32; 3],
    inv_focal: f32,
}

impl<'a> Caster<'a> {
    fn new(model: &CameraModel, rays: &'a RayTable, pose: &Isometry3<f64>) -> Self {
        let m = pose.rotation.to_rotation_matrix();
        let m = m.matrix();
        let t = pose.translation.vector;
        Self {
            rays,
            rot: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)] as f32)),
            centre: [t.x as f32, t.y as f32, t.z as f32],
            inv_focal: (1.0 / model.fx) as f32,
        }
    }

    #[inline]
    fn cast(&self, u: usize, v: usize) -> Hit {
        let [rx, ry] = self.rays.rays[v * self.rays.width + u];
        let r = &self.rot;
        let d = [
            r[0][0] * rx + r[0][1] * ry + r[0][2],
            r[1][0] * rx + r[1][1] * ry + r[1][2],
            r[2][0] * rx + r[2][1] * ry + r[2][2],
        ];
        let norm2 = rx * rx + ry * ry + 1.0;
        if d[2] > -HORIZON_EPS {
            return Hit::Sky(d[2] / norm2.sqrt());
        }
        let inv_dz = 1.0 / d[2];
        let t = -self.centre[2] * inv_dz;
        // Pixel angle 1 / (f |d|) times the range t |d|, over the grazing sine -d_z / |d|.
        let footprint = self.centre[2] * self.inv_focal * norm2 * inv_dz * inv_dz;
        Hit::Ground(
            self.centre[0] + t * d[0],
            self.centre[1] + t * d[1],
            footprint,
        )
    }
}

/// Everything one camera frame needs.
pub(crate) struct Shot<'a> {
    /// The world.
    pub world: &'a World,
    /// The camera.
    pub model: &'a CameraModel,
    /// Its ray table.
    pub rays: &'a RayTable,
    /// Pose of the optical frame in the world at the stamp.
    pub pose: Isometry3<f64>,
    /// Night lighting and temperatures.
    pub night: bool,
    /// Seed of this frame's sensor noise.
    pub noise_seed: u64,
}

impl Shot<'_> {
    /// `rgb8` image.
    pub fn render_rgb(&self) -> ImageData {
        let (w, h) = (self.model.width as usize, self.model.height as usize);
        let caster = Caster::new(self.model, self.rays, &self.pose);
        let (exposure, dark, sigma) = if self.night {
            (NIGHT_EXPOSURE, NIGHT_DARK_LEVEL, RGB_NOISE_DN.1)
        } else {
            (DAY_EXPOSURE, 0.0, RGB_NOISE_DN.0)
        };
        let scale = exposure * 255.0;
        let sampler = self.world.sampler();
        let mut data = vec![0u8; w * h * 3];
        data.par_chunks_mut(w * 3).enumerate().for_each(|(v, row)| {
            let mut cursor = SurfaceCursor::default();
            for (u, px) in row.chunks_exact_mut(3).enumerate() {
                let rgb = match caster.cast(u, v) {
                    Hit::Sky(up) => sky_rgb(up, self.night),
                    Hit::Ground(x, y, fp) => {
                        let s = sampler.sample(&mut cursor, x, y, fp);
                        self.world.albedo(&s)
                    }
                };
                let n = mix64(self.noise_seed ^ (v * w + u) as u64);
                for (c, (out, value)) in px.iter_mut().zip(rgb).enumerate() {
                    let dn = value * scale + dark + sigma * uniform_bits(n, 16 * c as u32);
                    *out = round_i32(dn).clamp(0, 255) as u8;
                }
            }
        });
        ImageData {
            frame_id: self.model.frame_id.clone(),
            width: self.model.width,
            height: self.model.height,
            encoding: "rgb8",
            step: self.model.width * 3,
            data,
        }
    }

    /// `mono16` raw thermal image (little-endian counts, linear in temperature).
    pub fn render_ir(&self, fpn_seed: u64) -> ImageData {
        let (w, h) = (self.model.width as usize, self.model.height as usize);
        let caster = Caster::new(self.model, self.rays, &self.pose);
        let fpn: Vec<f32> = (0..w)
            .map(|u| (IR_COLUMN_FPN_COUNTS * gaussian(hash3(fpn_seed, u as u64, 0))) as f32)
            .collect();
        let sampler = self.world.sampler();
        let mut data = vec![0u8; w * h * 2];
        data.par_chunks_mut(w * 2).enumerate().for_each(|(v, row)| {
            let mut cursor = SurfaceCursor::default();
            for u in 0..w {
                let temperature = match caster.cast(u, v) {
                    Hit::Sky(up) => sky_temperature_c(up, self.night),
                    Hit::Ground(x, y, fp) => {
                        let s = sampler.sample(&mut cursor, x, y, fp * IR_BLUR);
                        self.world.temperature_c(&s, self.night)
                    }
                };
                let noise =
                    IR_NOISE_COUNTS * gaussian_fast(mix64(self.noise_seed ^ (v * w + u) as u64));
                let counts = IR_COUNTS_AT_REFERENCE
                    + IR_COUNTS_PER_K * (temperature - IR_REFERENCE_C)
                    + fpn[u]
                    + noise;
                let c = round_i32(counts).clamp(0, 65535) as u16;
                row[2 * u..2 * u + 2].copy_from_slice(&c.to_le_bytes());
            }
        });
        ImageData {
            frame_id: self.model.frame_id.clone(),
            width: self.model.width,
            height: self.model.height,
            encoding: "mono16",
            step: self.model.width * 2,
            data,
        }
    }

    /// Ground-truth class of every pixel ([`SKY_CLASS`] above the horizon).
    pub fn render_classes(&self) -> ClassImage {
        let (w, h) = (self.model.width as usize, self.model.height as usize);
        let caster = Caster::new(self.model, self.rays, &self.pose);
        let mut classes = vec![SKY_CLASS; w * h];
        classes.par_chunks_mut(w).enumerate().for_each(|(v, row)| {
            let mut cursor = SurfaceCursor::default();
            for (u, out) in row.iter_mut().enumerate() {
                if let Hit::Ground(x, y, _) = caster.cast(u, v) {
                    *out = self.world.class_at_cached(&mut cursor, x, y).0;
                }
            }
        });
        ClassImage {
            width: self.model.width,
            height: self.model.height,
            classes,
        }
    }
}

/// Per-pixel terrain classes of a camera frame (row-major, [`SKY_CLASS`] for sky).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Class index per pixel.
    pub classes: Vec<u8>,
}

impl ClassImage {
    /// Class at pixel (u, v), `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<u8> {
        if u >= self.width || v >= self.height {
            return None;
        }
        self.classes
            .get(v as usize * self.width as usize + u as usize)
            .copied()
    }

    /// The terrain class a `side` x `side` window with top-left pixel (u0, v0) lies on: the
    /// class of at least `purity` (0..1] of its pixels, none of them sky; `None` for a window
    /// over a boundary, the horizon, or the image's edge.
    pub fn window_class(&self, u0: u32, v0: u32, side: u32, purity: f64) -> Option<u8> {
        if side == 0 || u0.checked_add(side)? > self.width || v0.checked_add(side)? > self.height {
            return None;
        }
        let mut counts = [0usize; 256];
        for v in v0..v0 + side {
            let row = v as usize * self.width as usize;
            for u in u0..u0 + side {
                let c = *self.classes.get(row + u as usize)?;
                if c == SKY_CLASS {
                    return None;
                }
                counts[usize::from(c)] += 1;
            }
        }
        let (class, n) = counts
            .iter()
            .enumerate()
            .max_by_key(|(c, n)| (**n, std::cmp::Reverse(*c)))?;
        let all = (side as usize * side as usize) as f64;
        (*n as f64 >= purity * all).then_some(class as u8)
    }
}
