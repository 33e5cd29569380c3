//! Deterministic 2-D layout of terrain patches: a domain-warped jittered-grid Voronoi diagram
//! whose cells draw their class from a hash.

use serde::{Deserialize, Serialize};

use super::terrain::TerrainClassId;
use crate::noise::{floor_i32, lattice_hash, mix64};

/// Side of the Voronoi lattice cells in metres (patches are about this size).
pub const CELL_SIZE_M: f32 = 4.0;
/// How far a site may move from its lattice-cell centre, as a fraction of the cell.
pub const SITE_JITTER: f32 = 0.9;

/// Parameters that, with this code, recompute [`super::World::class_at`] anywhere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LayoutParams {
    /// World seed.
    pub seed: u64,
    /// Layout variant: the first one (from 0) whose route crossed every class.
    pub variant: u32,
    /// Voronoi lattice cell size, metres.
    pub cell_size_m: f32,
    /// Site jitter as a fraction of the cell.
    pub site_jitter: f32,
    /// Domain-warp amplitude, metres.
    pub warp_amplitude_m: f32,
    /// Domain-warp wavelength, metres.
    pub warp_wavelength_m: f32,
    /// Number of classes the cells draw from.
    pub class_count: u8,
    /// How it is computed, in words.
    pub algorithm: String,
}

/// Where a point lies in the layout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellHit {
    /// Class of the patch containing the point.
    pub class: TerrainClassId,
    /// Class of the nearest other patch.
    pub neighbour: TerrainClassId,
    /// Distance (in warped coordinates, metres) to the border with that patch.
    pub border_distance_m: f32,
}

/// Sites in a 3x3 lattice neighbourhood.
const NEIGHBOURS: usize = 9;
/// Slack (m) kept off the distance to the lattice-cell edges against rounding.
const EDGE_SLACK_M: f32 = 1e-4;
/// Slack (m^2) kept off the nearest-site margins against rounding.
const MARGIN_SLACK_M2: f32 = 1e-4;

/// The 3x3 lattice neighbourhood last used, so that neighbouring samples (consecutive
/// pixels of a row) skip recomputing the sites, and a disc around the last fully evaluated
/// point within which the nearest site provably stays the same.
///
/// For sites s_b (nearest at anchor a) and s_k, |p - s_k|^2 - |p - s_b|^2 differs from its
/// value at a by at most 2 |p - a| |s_k - s_b|, so s_b stays nearest while
/// |p - a| < min over k of margin_k(a) / (2 |s_k - s_b|) (the distance to the cell border);
/// the disc is also kept inside the lattice cell of a, whose 3x3 neighbourhood is the one the
/// nearest site is chosen from.
#[derive(Clone, Debug)]
pub(crate) struct LayoutCursor {
    cell: (i32, i32),
    xs: [f32; NEIGHBOURS],
    ys: [f32; NEIGHBOURS],
    classes: [u8; NEIGHBOURS],
    anchor: (f32, f32),
    /// Squared radius of the disc around `anchor`; negative when there is none.
    radius2: f32,
    class: u8,
}

impl Default for LayoutCursor {
    fn default() -> Self {
        Self {
            cell: (i32::MIN, i32::MIN),
            xs: [0.0; NEIGHBOURS],
            ys: [0.0; NEIGHBOURS],
            classes: [0; NEIGHBOURS],
            anchor: (0.0, 0.0),
            radius2: -1.0,
            class: 0,
        }
    }
}

/// The patch layout (evaluated at points already moved by the world's domain warp).
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    params: LayoutParams,
    site_seed: u32,
    class_seed: u32,
}

impl Layout {
    /// Variant 0 of the layout of `seed` over `class_count` classes; `warp` gives the
    /// amplitude and wavelength of the domain warp applied before (for the parameters).
    pub fn new(seed: u64, class_count: u8, warp: (f32, f32)) -> Self {
        let base = mix64(seed ^ 0x1a70_u64.rotate_left(40));
        let layout = Self {
            params: LayoutParams {
                seed,
                variant: 0,
                cell_size_m: CELL_SIZE_M,
                site_jitter: SITE_JITTER,
                warp_amplitude_m: warp.0,
                warp_wavelength_m: warp.1,
                class_count,
                algorithm: "p' = p + warp(p) (two value-noise octaves tabulated on the \
                            world's periodic 512x512 coarse raster, bilinear); nearest jittered \
                            lattice site to p' among the 3x3 neighbouring cells; class = \
                            hash(cell, variant) mod class_count"
                    .to_owned(),
            },
            site_seed: (base >> 32) as u32,
            class_seed: 0,
        };
        layout.with_variant(0)
    }

    /// The same sites and warp with the classes of variant `variant`.
    pub fn with_variant(&self, variant: u32) -> Self {
        let vseed = mix64(mix64(self.params.seed ^ 0xc1a5) ^ u64::from(variant));
        let mut out = self.clone();
        out.params.variant = variant;
        out.class_seed = (vseed >> 32) as u32;
        out
    }

    /// The parameters (for the truth file).
    pub fn params(&self) -> &LayoutParams {
        &self.params
    }

    #[inline]
    fn site(&self, i: i32, j: i32) -> (f32, f32) {
        const SCALE: f32 = 1.0 / 65536.0;
        let h = lattice_hash(self.site_seed, i, j);
        let u = (h & 0xffff) as f32 * SCALE - 0.5;
        let v = (h >> 16) as f32 * SCALE - 0.5;
        (
            (i as f32 + 0.5 + SITE_JITTER * u) * CELL_SIZE_M,
            (j as f32 + 0.5 + SITE_JITTER * v) * CELL_SIZE_M,
        )
    }

    #[inline]
    fn cell_class(&self, i: i32, j: i32) -> u8 {
        let h = lattice_hash(self.class_seed, i, j);
        ((h >> 8) % u32::from(self.params.class_count.max(1))) as u8
    }

    /// Lattice cell of a warped point.
    #[inline]
    fn lattice_cell(wx: f32, wy: f32) -> (i32, i32) {
        (
            floor_i32(wx * (1.0 / CELL_SIZE_M)),
            floor_i32(wy * (1.0 / CELL_SIZE_M)),
        )
    }

    /// Fills the cursor with the sites of the 3x3 neighbourhood of `cell`.
    fn refill(&self, cursor: &mut LayoutCursor, cell: (i32, i32)) {
        cursor.cell = cell;
        for k in 0..NEIGHBOURS {
            let (i, j) = (cell.0 + (k % 3) as i32 - 1, cell.1 + (k / 3) as i32 - 1);
            (cursor.xs[k], cursor.ys[k]) = self.site(i, j);
            cursor.classes[k] = self.cell_class(i, j);
        }
    }

    /// Squared distances from warped point (wx, wy) to the cursor's sites.
    #[inline]
    fn distances(cursor: &LayoutCursor, wx: f32, wy: f32) -> [f32; NEIGHBOURS] {
        std::array::from_fn(|k| {
            let (dx, dy) = (cursor.xs[k] - wx, cursor.ys[k] - wy);
            dx * dx + dy * dy
        })
    }

    /// Class at warped point (wx, wy), reusing `cursor` when the lattice cell is the same.
    #[inline]
    pub fn class_at_cached(&self, cursor: &mut LayoutCursor, wx: f32, wy: f32) -> TerrainClassId {
        // The disc lies inside the anchor's lattice cell, so no cell lookup is needed in it.
        let (dx, dy) = (wx - cursor.anchor.0, wy - cursor.anchor.1);
        if dx * dx + dy * dy < cursor.radius2 {
            return TerrainClassId(cursor.class);
        }
        let cell = Self::lattice_cell(wx, wy);
        if cell != cursor.cell {
            self.refill(cursor, cell);
        }
        let d = Self::distances(cursor, wx, wy);
        let (mut a, mut best) = (0, d[0]);
        for (k, &dk) in d.iter().enumerate().skip(1) {
            if dk < best {
                (a, best) = (k, dk);
            }
        }
        let (sx, sy) = (cursor.xs[a], cursor.ys[a]);
        let mut radius = f32::INFINITY;
        for k in (0..NEIGHBOURS).filter(|&k| k != a) {
            let sep = ((cursor.xs[k] - sx).powi(2) + (cursor.ys[k] - sy).powi(2)).sqrt();
            let margin = (d[k] - best - MARGIN_SLACK_M2).max(0.0);
            radius = radius.min(margin / (2.0 * sep.max(1e-6)));
        }
        let (x0, y0) = (
            cursor.cell.0 as f32 * CELL_SIZE_M,
            cursor.cell.1 as f32 * CELL_SIZE_M,
        );
        let to_edge = (wx - x0)
            .min(x0 + CELL_SIZE_M - wx)
            .min(wy - y0)
            .min(y0 + CELL_SIZE_M - wy);
        radius = radius.min(to_edge - EDGE_SLACK_M).max(0.0);
        cursor.anchor = (wx, wy);
        cursor.radius2 = radius * radius;
        cursor.class = cursor.classes[a];
        TerrainClassId(cursor.class)
    }

    /// Indices of the nearest and second-nearest of the distances `d` (first wins ties).
    #[inline]
    fn two_nearest(d: &[f32; NEIGHBOURS]) -> [usize; 2] {
        let (mut a, mut b) = (0, usize::MAX);
        for k in 1..NEIGHBOURS {
            if d[k] < d[a] {
                b = a;
                a = k;
            } else if b == usize::MAX || d[k] < d[b] {
                b = k;
            }
        }
        [a, b]
    }

    /// Patch, neighbouring patch and distance to their border at warped point (wx, wy).
    pub fn locate(&self, wx: f32, wy: f32) -> CellHit {
        let mut cursor = LayoutCursor::default();
        self.refill(&mut cursor, Self::lattice_cell(wx, wy));
        let d = Self::distances(&cursor, wx, wy);
        let [a, b] = Self::two_nearest(&d);
        let (s1, s2) = ((cursor.xs[a], cursor.ys[a]), (cursor.xs[b], cursor.ys[b]));
        let sep = ((s2.0 - s1.0).powi(2) + (s2.1 - s1.1).powi(2))
            .sqrt()
            .max(1e-6);
        CellHit {
            class: TerrainClassId(cursor.classes[a]),
            neighbour: TerrainClassId(cursor.classes[b]),
            border_distance_m: (d[b] - d[a]) / (2.0 * sep),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class_at(layout: &Layout, x: f32, y: f32) -> TerrainClassId {
        layout.class_at_cached(&mut LayoutCursor::default(), x, y)
    }

    #[test]
    fn patches_are_a_few_metres_and_use_every_class() {
        let layout = Layout::new(3, 5, (0.0, 1.0));
        let mut counts = [0usize; 5];
        let mut changes = 0;
        let mut prev = class_at(&layout, 0.0, 0.0);
        for i in 0..4000 {
            let x = i as f32 * 0.025; // a 100 m line
            let c = class_at(&layout, x, 0.37 * x);
            counts[usize::from(c.0)] += 1;
            if c != prev {
                changes += 1;
                prev = c;
            }
        }
        assert!(counts.iter().all(|&n| n > 0), "{counts:?}");
        // ~107 m at ~4 m patches, minus neighbours of equal class.
        assert!((10..60).contains(&changes), "{changes} class changes");
    }

    #[test]
    fn locate_and_cursor_agree_with_class_at() {
        let layout = Layout::new(11, 5, (0.0, 1.0)).with_variant(2);
        let mut cursor = LayoutCursor::default();
        for i in 0..500 {
            let (x, y) = (i as f32 * 0.173 - 40.0, (i as f32 * 0.61).sin() * 30.0);
            let hit = layout.locate(x, y);
            assert_eq!(hit.class, class_at(&layout, x, y));
            assert_eq!(hit.class, layout.class_at_cached(&mut cursor, x, y));
            assert!(hit.border_distance_m >= 0.0);
        }
    }
}
