//! The room each seed lays out anew: boxes on the floor and up high, free-standing panels,
//! posters on the walls, a light, and how every face looks to each sensor.

use super::appearance::{Appearance, LidarMode, LidarResponse, ThermalResponse, ThermalSpot};
use super::geometry::{Scene, Solid, SurfaceId};
use super::pattern::Pattern;
use crate::rig::BASE_HEIGHT_M;
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Nearest and farthest distance of an object from the rig, metres.
pub const OBJECT_RANGE_M: (f64, f64) = (1.5, 5.0);
/// Half the bearing fan objects are placed in (the cameras' common view), degrees.
const BEARING_HALF_DEG: f64 = 28.0;
/// Where distances and bearings are measured from (between the cameras), base_link.
const VIEW_ORIGIN: [f64; 3] = [0.5, 0.0, 0.6];
/// Room air temperature, Celsius.
const AMBIENT_C: f64 = 22.0;
/// Placement attempts per object before it is left out.
const PLACEMENT_TRIES: usize = 60;
/// Thickness of wall posters, metres.
const POSTER_THICKNESS_M: f64 = 0.004;
/// Thickness of free-standing panels, metres.
const PANEL_THICKNESS_M: f64 = 0.03;

/// What a solid is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolidKind {
    /// A box standing on the floor.
    LowBox,
    /// A box up high (on a shelf bracket, hanging).
    HighBox,
    /// A free-standing board.
    Panel,
    /// A poster on a wall.
    Poster,
}

/// One solid of the layout, as the truth lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolidRecord {
    /// What it is.
    pub kind: SolidKind,
    /// Centre, base_link, metres.
    pub centre: [f64; 3],
    /// Yaw, degrees.
    pub yaw_deg: f64,
    /// Full size, metres.
    pub size: [f64; 3],
}

/// The laid-out lab.
#[derive(Clone, Debug)]
pub struct LabLayout {
    /// Geometry.
    pub scene: Scene,
    /// Kind of each solid.
    pub kinds: Vec<SolidKind>,
    /// Looks of each face of each body (room first).
    pub faces: Vec<[Appearance; 6]>,
    /// The ceiling lamp, base_link.
    pub light: Point3<f64>,
}

fn colour(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let base: f64 = rng.random_range(0.08..0.85);
    [
        (base * rng.random_range(0.6..1.4f64)).clamp(0.03, 0.95),
        (base * rng.random_range(0.6..1.4f64)).clamp(0.03, 0.95),
        (base * rng.random_range(0.6..1.4f64)).clamp(0.03, 0.95),
    ]
}

fn pattern(rng: &mut ChaCha8Rng, poster: bool) -> Pattern {
    let seed = rng.random::<u64>();
    if poster {
        return match rng.random_range(0..3) {
            0 => Pattern::Checker {
                side_m: rng.random_range(0.05..0.15),
            },
            _ => Pattern::Print {
                cell_m: rng.random_range(0.025..0.07),
                seed,
                fill: rng.random_range(0.35..0.65),
            },
        };
    }
    match rng.random_range(0..5) {
        0 | 1 => Pattern::Plain,
        2 => Pattern::Stripes {
            period_m: rng.random_range(0.06..0.3),
            angle: rng.random_range(0.0..std::f64::consts::PI),
            duty: rng.random_range(0.2..0.6),
        },
        3 => Pattern::Blobs {
            scale_m: rng.random_range(0.08..0.4),
            seed,
        },
        _ => Pattern::Print {
            cell_m: rng.random_range(0.04..0.1),
            seed,
            fill: 0.3,
        },
    }
}

fn lidar(rng: &mut ChaCha8Rng) -> LidarResponse {
    let mode = match rng.random_range(0..10) {
        0..=3 => LidarMode::Follow,
        4..=6 => LidarMode::Inverted,
        7 | 8 => LidarMode::Flat,
        _ => LidarMode::Own(Pattern::Stripes {
            period_m: rng.random_range(0.1..0.4),
            angle: rng.random_range(0.0..std::f64::consts::PI),
            duty: 0.3,
        }),
    };
    LidarResponse {
        base: rng.random_range(15.0..120.0),
        gain: rng.random_range(30.0..110.0),
        mode,
    }
}

fn spots(rng: &mut ChaCha8Rng, n: usize, extent: (f64, f64)) -> Vec<ThermalSpot> {
    (0..n)
        .map(|_| ThermalSpot {
            at: (
                rng.random_range(-extent.0..extent.0),
                rng.random_range(-extent.1..extent.1),
            ),
            radius_m: rng.random_range(0.05..0.4),
            amplitude_k: rng.random_range(-3.0..6.0),
        })
        .collect()
}

fn thermal(rng: &mut ChaCha8Rng, same_as_room: bool, extent: (f64, f64)) -> ThermalResponse {
    let base_c = if same_as_room {
        AMBIENT_C + rng.random_range(-0.15..0.15)
    } else {
        AMBIENT_C + rng.random_range(1.0..9.0) * if rng.random_bool(0.7) { 1.0 } else { -0.6 }
    };
    ThermalResponse {
        base_c,
        shared_k: if rng.random_bool(0.3) {
            rng.random_range(-0.8..0.8)
        } else {
            0.0
        },
        own: Pattern::Blobs {
            scale_m: rng.random_range(0.1..0.5),
            seed: rng.random::<u64>(),
        },
        own_k: rng.random_range(0.0..2.0),
        per_m_up_k: rng.random_range(-0.5..1.5),
        spots: {
            let n = rng.random_range(0..3);
            spots(rng, n, extent)
        },
    }
}

fn appearance(
    rng: &mut ChaCha8Rng,
    poster: bool,
    same_as_room: bool,
    extent: (f64, f64),
) -> Appearance {
    Appearance {
        colour: colour(rng),
        ink: colour(rng),
        pattern: pattern(rng, poster),
        lidar: lidar(rng),
        thermal: thermal(rng, same_as_room, extent),
    }
}

/// Whether the footprint circle of `s` keeps clear of every solid in `others` that overlaps
/// it in height.
fn clear_of(s: &Solid, others: &[Solid]) -> bool {
    let r = s.half.x.hypot(s.half.y);
    others.iter().all(|o| {
        let ro = o.half.x.hypot(o.half.y);
        let dz = (s.centre.z - o.centre.z).abs() < s.half.z + o.half.z + 0.05;
        let d = (s.centre.xy() - o.centre.xy()).norm();
        !dz || d > r + ro + 0.1
    })
}

impl LabLayout {
    /// The room and its contents for `seed`.
    pub fn new(seed: u64) -> LabLayout {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x1ab0_5ce7_e000_0001);
        let floor = -BASE_HEIGHT_M;
        let room_min = Point3::new(-2.5, -rng.random_range(3.2..4.5), floor);
        let room_max = Point3::new(
            rng.random_range(5.6..7.0),
            rng.random_range(3.2..4.5),
            floor + rng.random_range(2.5..3.2),
        );
        let view = Vector3::from(VIEW_ORIGIN);
        let mut solids: Vec<Solid> = Vec::new();
        let mut kinds = Vec::new();
        let plan = [
            (SolidKind::LowBox, rng.random_range(6..10)),
            (SolidKind::HighBox, rng.random_range(2..5)),
            (SolidKind::Panel, rng.random_range(2..4)),
        ];
        for (kind, count) in plan {
            for _ in 0..count {
                for _ in 0..PLACEMENT_TRIES {
                    let d = rng.random_range(OBJECT_RANGE_M.0..OBJECT_RANGE_M.1);
                    let bearing = rng
                        .random_range(-BEARING_HALF_DEG..BEARING_HALF_DEG)
                        .to_radians();
                    let (x, y) = (view.x + d * bearing.cos(), view.y + d * bearing.sin());
                    let (half, bottom) = match kind {
                        SolidKind::LowBox => (
                            Vector3::new(
                                rng.random_range(0.12..0.45),
                                rng.random_range(0.12..0.45),
                                rng.random_range(0.1..0.6),
                            ),
                            floor,
                        ),
                        SolidKind::HighBox => (
                            Vector3::new(
                                rng.random_range(0.1..0.35),
                                rng.random_range(0.1..0.35),
                                rng.random_range(0.08..0.3),
                            ),
                            floor + rng.random_range(0.9..1.9),
                        ),
                        _ => (
                            Vector3::new(
                                PANEL_THICKNESS_M / 2.0,
                                rng.random_range(0.2..0.5),
                                rng.random_range(0.25..0.6),
                            ),
                            floor + rng.random_range(0.0..0.5),
                        ),
                    };
                    let yaw = match kind {
                        // Panels face the rig within +-45 deg.
                        SolidKind::Panel => bearing + rng.random_range(-0.8..0.8),
                        _ => rng.random_range(0.0..std::f64::consts::PI),
                    };
                    let s = Solid {
                        centre: Point3::new(x, y, bottom + half.z),
                        yaw,
                        half,
                    };
                    let inside =
                        x + 0.7 < room_max.x && y.abs() + 0.7 < room_max.y.min(-room_min.y);
                    if inside && clear_of(&s, &solids) {
                        solids.push(s);
                        kinds.push(kind);
                        break;
                    }
                }
            }
        }
        // Posters on the far wall and the side walls, in the cameras' view.
        for _ in 0..rng.random_range(3..7) {
            let half = Vector3::new(
                POSTER_THICKNESS_M / 2.0,
                rng.random_range(0.2..0.5),
                rng.random_range(0.15..0.4),
            );
            let z = floor + rng.random_range(0.5..2.0);
            let (centre, yaw) = if rng.random_bool(0.6) {
                (
                    Point3::new(room_max.x - half.x, rng.random_range(-2.0..2.0), z),
                    0.0,
                )
            } else {
                let side = if rng.random_bool(0.5) {
                    room_max.y - half.x
                } else {
                    room_min.y + half.x
                };
                (
                    Point3::new(rng.random_range(3.0..room_max.x - 0.6), side, z),
                    std::f64::consts::FRAC_PI_2,
                )
            };
            solids.push(Solid { centre, yaw, half });
            kinds.push(SolidKind::Poster);
        }
        let room_extent = (room_max.x - room_min.x).max(room_max.y - room_min.y) / 2.0;
        let mut faces = Vec::new();
        let room_faces: [Appearance; 6] = std::array::from_fn(|_| {
            let mut a = appearance(&mut rng, false, true, (room_extent, room_extent));
            let n = rng.random_range(2..6);
            a.thermal.spots = spots(&mut rng, n, (room_extent, 1.5));
            a
        });
        faces.push(room_faces);
        for kind in &kinds {
            let poster = *kind == SolidKind::Poster;
            let same = poster || rng.random_bool(0.35);
            let a = appearance(&mut rng, poster, same, (0.5, 0.5));
            faces.push(std::array::from_fn(|f| {
                let mut face = a.clone();
                // Posters print on their two big faces only; box faces vary a little.
                if poster && f / 2 != 0 {
                    face.pattern = Pattern::Plain;
                }
                if !poster {
                    face.colour = face.colour.map(|c| (c * (0.9 + 0.04 * f as f64)).min(0.95));
                }
                face
            }));
        }
        let light = Point3::new(
            rng.random_range(0.5..4.0),
            rng.random_range(-2.0..2.0),
            room_max.z - 0.05,
        );
        LabLayout {
            scene: Scene {
                room_min,
                room_max,
                solids,
            },
            kinds,
            faces,
            light,
        }
    }

    /// Looks of a surface.
    pub fn appearance(&self, s: SurfaceId) -> &Appearance {
        let face = usize::from(s.face).min(5);
        &self.faces[usize::from(s.body).min(self.faces.len() - 1)][face]
    }

    /// The solids as the truth lists them.
    pub fn records(&self) -> Vec<SolidRecord> {
        self.scene
            .solids
            .iter()
            .zip(&self.kinds)
            .map(|(s, k)| SolidRecord {
                kind: *k,
                centre: [s.centre.x, s.centre.y, s.centre.z],
                yaw_deg: s.yaw.to_degrees(),
                size: [2.0 * s.half.x, 2.0 * s.half.y, 2.0 * s.half.z],
            })
            .collect()
    }
}

/// Ambient temperature of the lab, Celsius.
pub fn ambient_c() -> f64 {
    AMBIENT_C
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_seed_lays_out_a_new_room_within_range() {
        let a = LabLayout::new(1);
        let b = LabLayout::new(2);
        assert_ne!(a.records(), b.records());
        assert_eq!(LabLayout::new(1).records(), a.records());
        for layout in [a, b] {
            let low = layout
                .kinds
                .iter()
                .filter(|k| **k == SolidKind::LowBox)
                .count();
            let high = layout
                .kinds
                .iter()
                .filter(|k| **k == SolidKind::HighBox)
                .count();
            assert!(low >= 4 && high >= 1, "{low} low, {high} high");
            for (s, k) in layout.scene.solids.iter().zip(&layout.kinds) {
                if *k == SolidKind::Poster {
                    continue;
                }
                let d = (s.centre.coords.xy() - Vector3::from(VIEW_ORIGIN).xy()).norm();
                assert!(
                    d >= OBJECT_RANGE_M.0 - 1e-9 && d <= OBJECT_RANGE_M.1 + 1e-9,
                    "{d}"
                );
            }
        }
    }
}
