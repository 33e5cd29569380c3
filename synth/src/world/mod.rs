//! The synthetic world: a flat ground plane z = 0 in a local ENU frame (x east, y north,
//! z up) anchored at the IISc off-road area, covered with terrain patches, under a sky.

mod coarse;
mod layout;
mod sky;
mod terrain;
mod texture;
mod tile;

pub use coarse::{COARSE_PERIOD_M, WARP_AMPLITUDE_M};
pub use layout::{CellHit, LayoutParams, CELL_SIZE_M};
pub use sky::{sky_rgb, sky_temperature_c};
pub use terrain::{TerrainClass, TerrainClassId, DETAIL_OCTAVES};
pub use texture::Surface;

use std::sync::{Arc, OnceLock};

use crate::geodesy::GeoPoint;
use coarse::{Coarse, CoarseCursor};
use layout::{Layout, LayoutCursor};
use texture::Texture;
use tile::MipCursor;

/// Latitude of the world origin: 13 deg 01' 05.4" N.
pub const ORIGIN_LATITUDE_DEG: f64 = 13.0 + 1.0 / 60.0 + 5.4 / 3600.0;
/// Longitude of the world origin: 77 deg 34' 02.0" E.
pub const ORIGIN_LONGITUDE_DEG: f64 = 77.0 + 34.0 / 60.0 + 2.0 / 3600.0;
/// Height of the world origin (the ground) above the WGS84 ellipsoid, metres.
pub const ORIGIN_ALTITUDE_M: f64 = 920.0;
/// Width of the band around a patch border over which the vibration strength blends, metres.
const VIBRATION_BLEND_M: f32 = 0.3;

/// What consecutive nearby samples share: the coarse raster cell and the layout
/// neighbourhood (results are the same as without it).
#[derive(Clone, Debug, Default)]
pub(crate) struct SurfaceCursor {
    layout: LayoutCursor,
    coarse: CoarseCursor,
    fine: MipCursor,
}

/// Borrowed tables of a world, for renderers sampling many points.
pub(crate) struct SurfaceSampler<'a> {
    coarse: &'a Coarse,
    layout: &'a Layout,
    texture: &'a Texture,
}

impl SurfaceSampler<'_> {
    /// See [`World::surface`]; `cursor` carries the layout neighbourhood between samples.
    #[inline]
    pub fn sample(&self, cursor: &mut SurfaceCursor, x: f32, y: f32, footprint: f32) -> Surface {
        let coarse = self.coarse.sample_cached(&mut cursor.coarse, x, y);
        let class =
            self.layout
                .class_at_cached(&mut cursor.layout, coarse.warped.0, coarse.warped.1);
        let (detail, tint) = self
            .texture
            .sample(class, &coarse, &mut cursor.fine, x, y, footprint);
        Surface {
            class,
            detail,
            tint,
        }
    }
}

/// Ground, terrain layout and textures.
#[derive(Clone, Debug)]
pub struct World {
    seed: u64,
    classes: Vec<TerrainClass>,
    coarse: Arc<Coarse>,
    layout: Layout,
    /// Tabulated on first use (about 0.1 s; only renderers need it).
    texture: OnceLock<Arc<Texture>>,
}

impl World {
    /// The world of `seed` with layout variant 0.
    pub fn new(seed: u64) -> Self {
        let classes = terrain::standard_classes();
        let count = u8::try_from(classes.len()).unwrap_or(u8::MAX);
        let coarse = Coarse::new(seed);
        Self {
            seed,
            layout: Layout::new(seed, count, (WARP_AMPLITUDE_M, coarse.warp_wavelength)),
            coarse: Arc::new(coarse),
            classes,
            texture: OnceLock::new(),
        }
    }

    /// The same world with the patch classes of layout variant `variant` (same patch shapes
    /// and textures).
    pub fn with_variant(&self, variant: u32) -> Self {
        Self {
            layout: self.layout.with_variant(variant),
            ..self.clone()
        }
    }

    fn texture(&self) -> &Texture {
        self.texture
            .get_or_init(|| Arc::new(Texture::new(self.seed, &self.classes, &self.coarse)))
    }

    /// Geodetic position of the ENU origin (on the ground).
    pub fn origin(&self) -> GeoPoint {
        GeoPoint {
            latitude_deg: ORIGIN_LATITUDE_DEG,
            longitude_deg: ORIGIN_LONGITUDE_DEG,
            altitude_m: ORIGIN_ALTITUDE_M,
        }
    }

    /// All terrain classes, indexed by [`TerrainClassId`].
    pub fn classes(&self) -> &[TerrainClass] {
        &self.classes
    }

    /// One class (the first one for an id out of range, which this world never produces).
    pub fn class(&self, id: TerrainClassId) -> &TerrainClass {
        self.classes
            .get(usize::from(id.0))
            .unwrap_or(&self.classes[0])
    }

    /// Terrain class at ground point (x, y) of the ENU frame.
    pub fn class_at(&self, x: f64, y: f64) -> TerrainClassId {
        self.class_at_cached(&mut SurfaceCursor::default(), x as f32, y as f32)
    }

    /// [`World::class_at`] on single-precision coordinates with a layout cursor.
    #[inline]
    pub(crate) fn class_at_cached(
        &self,
        cursor: &mut SurfaceCursor,
        x: f32,
        y: f32,
    ) -> TerrainClassId {
        let (wx, wy) = self.coarse.sample_cached(&mut cursor.coarse, x, y).warped;
        self.layout.class_at_cached(&mut cursor.layout, wx, wy)
    }

    /// Class, neighbouring class and border distance at (x, y).
    pub fn locate(&self, x: f64, y: f64) -> CellHit {
        let (wx, wy) = self.coarse.sample(x as f32, y as f32).warped;
        self.layout.locate(wx, wy)
    }

    /// Parameters of the layout (enough to recompute [`World::class_at`] with this code).
    pub fn layout_params(&self) -> &LayoutParams {
        self.layout.params()
    }

    /// Surface sample at (x, y), area-averaged over a footprint of `footprint` metres.
    pub fn surface(&self, x: f32, y: f32, footprint: f32) -> Surface {
        self.sampler()
            .sample(&mut SurfaceCursor::default(), x, y, footprint)
    }

    /// The tables a renderer samples, fetched once per frame.
    pub(crate) fn sampler(&self) -> SurfaceSampler<'_> {
        SurfaceSampler {
            coarse: &self.coarse,
            layout: &self.layout,
            texture: self.texture(),
        }
    }

    /// RGB colour of a surface sample (display values, 0..1 at exposure 1).
    #[inline]
    pub fn albedo(&self, s: &Surface) -> [f32; 3] {
        self.class(s.class).albedo(s)
    }

    /// Temperature of a surface sample in the day or night run, Celsius.
    #[inline]
    pub fn temperature_c(&self, s: &Surface, night: bool) -> f32 {
        self.class(s.class).temperature_c(s, night)
    }

    /// LiDAR reflectivity (0..255) of a surface sample.
    #[inline]
    pub fn reflectivity(&self, s: &Surface) -> f32 {
        self.class(s.class).reflectivity_of(s)
    }

    /// Vertical-vibration RMS (m/s^2 at the reference speed) of the ground at (x, y): the
    /// class value, blended with the neighbouring patch within 0.3 m of a border so that it
    /// changes continuously along the route.
    pub fn vibration_rms_at(&self, x: f64, y: f64) -> f64 {
        let hit = self.locate(x, y);
        let own = self.class(hit.class).vibration_rms;
        let other = self.class(hit.neighbour).vibration_rms;
        let t = f64::from((hit.border_distance_m / VIBRATION_BLEND_M).clamp(0.0, 1.0));
        let w = 0.5 + 0.5 * t * t * (3.0 - 2.0 * t);
        own * w + other * (1.0 - w)
    }
}
