//! Ray casting against the lab: an inward-facing room box and oriented solids standing in it.

use nalgebra::{Point3, Vector3};

/// Closest hit distance accepted, metres (rays start inside the room).
const MIN_T: f64 = 1e-6;

/// An oriented box: yawed about the vertical axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// Centre, world (base_link) coordinates, metres.
    pub centre: Point3<f64>,
    /// Rotation about z, radians.
    pub yaw: f64,
    /// Half extents along the box's own x, y, z, metres.
    pub half: Vector3<f64>,
}

/// Which surface a ray met.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SurfaceId {
    /// 0 for the room, 1 + index for a solid.
    pub body: u16,
    /// Face: axis * 2 + (1 if the positive side).
    pub face: u8,
}

/// A ray hit.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Distance along the (unit) ray, metres.
    pub t: f64,
    /// Surface met.
    pub surface: SurfaceId,
    /// Outward normal of the surface (towards the viewer), world.
    pub normal: Vector3<f64>,
    /// Position on the face in metres (two in-face coordinates of the local frame).
    pub face_uv: (f64, f64),
    /// World position.
    pub point: Point3<f64>,
}

impl Solid {
    fn to_local(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z)
    }

    fn to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
    }

    /// Entry distance and face of a ray from outside (slab test).
    fn enter(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<(f64, usize, bool)> {
        let lo = self.to_local(&(o - self.centre));
        let ld = self.to_local(d);
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut face = (0usize, false);
        for a in 0..3 {
            if ld[a].abs() < 1e-12 {
                if lo[a].abs() > self.half[a] {
                    return None;
                }
                continue;
            }
            let ta = (-self.half[a] - lo[a]) / ld[a];
            let tb = (self.half[a] - lo[a]) / ld[a];
            let (near, far, positive) = if ta < tb {
                (ta, tb, false)
            } else {
                (tb, ta, true)
            };
            if near > t0 {
                t0 = near;
                face = (a, positive);
            }
            t1 = t1.min(far);
        }
        (t0 <= t1 && t0 > MIN_T).then_some((t0, face.0, face.1))
    }

    /// Local position of a world point, for texture coordinates.
    fn local_point(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.to_local(&(p - self.centre))
    }
}

/// In-face coordinates for a face normal to `axis`.
fn face_uv(local: &Vector3<f64>, axis: usize) -> (f64, f64) {
    match axis {
        0 => (local.y, local.z),
        1 => (local.x, local.z),
        _ => (local.x, local.y),
    }
}

/// The room (inward box, axis-aligned) and the solids in it.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Room interior minimum corner.
    pub room_min: Point3<f64>,
    /// Room interior maximum corner.
    pub room_max: Point3<f64>,
    /// Boxes, posters and panels.
    pub solids: Vec<Solid>,
}

impl Scene {
    /// The nearest surface along the unit ray `d` from `o` (inside the room).
    pub fn cast(&self, o: &Point3<f64>, d: &Vector3<f64>) -> Option<Hit> {
        let mut best: Option<(f64, u16, usize, bool)> = None;
        for (i, s) in self.solids.iter().enumerate() {
            if let Some((t, axis, pos)) = s.enter(o, d) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, i as u16 + 1, axis, pos));
                }
            }
        }
        // Room walls: the exit of the ray from the room box.
        let mut wall: Option<(f64, usize, bool)> = None;
        for a in 0..3 {
            if d[a].abs() < 1e-12 {
                continue;
            }
            let (t, positive) = if d[a] > 0.0 {
                ((self.room_max[a] - o[a]) / d[a], true)
            } else {
                ((self.room_min[a] - o[a]) / d[a], false)
            };
            if t > MIN_T && wall.is_none_or(|w| t < w.0) {
                wall = Some((t, a, positive));
            }
        }
        if let Some((tw, a, pos)) = wall {
            if best.is_none_or(|b| tw < b.0) {
                let p = o + d * tw;
                let mut n = Vector3::zeros();
                n[a] = if pos { -1.0 } else { 1.0 };
                return Some(Hit {
                    t: tw,
                    surface: SurfaceId {
                        body: 0,
                        face: (a * 2 + usize::from(pos)) as u8,
                    },
                    normal: n,
                    face_uv: face_uv(&p.coords, a),
                    point: p,
                });
            }
        }
        let (t, body, axis, pos) = best?;
        let solid = &self.solids[usize::from(body - 1)];
        let p = o + d * t;
        let mut ln = Vector3::zeros();
        ln[axis] = if pos { 1.0 } else { -1.0 };
        Some(Hit {
            t,
            surface: SurfaceId {
                body,
                face: (axis * 2 + usize::from(pos)) as u8,
            },
            normal: solid.to_world(&ln),
            face_uv: face_uv(&solid.local_point(&p), axis),
            point: p,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene {
            room_min: Point3::new(-2.0, -3.0, -0.3),
            room_max: Point3::new(6.0, 3.0, 2.5),
            solids: vec![Solid {
                centre: Point3::new(3.0, 0.0, 0.2),
                yaw: 0.3,
                half: Vector3::new(0.3, 0.4, 0.5),
            }],
        }
    }

    #[test]
    fn rays_meet_the_box_face_then_the_wall() {
        let s = scene();
        let o = Point3::origin();
        let hit = s.cast(&o, &Vector3::x()).expect("box ahead");
        assert_eq!(hit.surface.body, 1);
        // The front face of the yawed box: centre 3 m minus half depth along the ray.
        assert!(hit.t > 2.5 && hit.t < 2.75, "{}", hit.t);
        assert!(hit.normal.dot(&Vector3::x()) < 0.0);
        let up = Vector3::new(0.0, 0.6, 0.8);
        let wall = s.cast(&o, &up).expect("ceiling");
        assert_eq!(wall.surface, SurfaceId { body: 0, face: 5 });
        assert!((wall.t - 2.5 / 0.8).abs() < 1e-12);
        assert!((wall.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }
}
