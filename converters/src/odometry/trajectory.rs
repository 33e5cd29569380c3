//! A trajectory: stamped poses of one body in one frame, interpolated (linear translation,
//! slerp rotation), refusing to extrapolate beyond a small bound or to bridge a gap.

use nalgebra::{Isometry3, Translation3};

/// A pose that cannot be given.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    #[error("{source_name}: no pose at {t_ns} ns: the trajectory covers {first_ns}..{last_ns} ns and extrapolates at most {max_ns} ns")]
    OutOfRange {
        source_name: String,
        t_ns: i64,
        first_ns: i64,
        last_ns: i64,
        max_ns: i64,
    },
    #[error("{source_name}: no pose at {t_ns} ns: it falls in a gap of {gap_ns} ns (at most {max_ns} ns are bridged)")]
    Gap {
        source_name: String,
        t_ns: i64,
        gap_ns: i64,
        max_ns: i64,
    },
    #[error("{source_name}: the trajectory is empty")]
    Empty { source_name: String },
}

/// Stamped poses of `body` in `frame`, sorted by stamp.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    pub name: String,
    pub frame: String,
    pub body: String,
    pub stamps: Vec<i64>,
    pub poses: Vec<Isometry3<f64>>,
}

impl Trajectory {
    /// Sorts by stamp; of equal stamps the first is kept.
    pub fn new(
        name: &str,
        frame: &str,
        body: &str,
        mut samples: Vec<(i64, Isometry3<f64>)>,
    ) -> Trajectory {
        samples.sort_by_key(|s| s.0);
        samples.dedup_by_key(|s| s.0);
        let (stamps, poses) = samples.into_iter().unzip();
        Trajectory {
            name: name.into(),
            frame: frame.into(),
            body: body.into(),
            stamps,
            poses,
        }
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.stamps.len()
    }

    /// Whether it has none.
    pub fn is_empty(&self) -> bool {
        self.stamps.is_empty()
    }

    /// The pose at `t`: interpolated between the bracketing samples (if they are at most
    /// `max_gap_ns` apart), or the end pose within `max_extrapolation_ns` of an end.
    pub fn at(
        &self,
        t: i64,
        max_extrapolation_ns: i64,
        max_gap_ns: i64,
    ) -> Result<Isometry3<f64>, PoseError> {
        let (Some(&first), Some(&last)) = (self.stamps.first(), self.stamps.last()) else {
            return Err(PoseError::Empty {
                source_name: self.name.clone(),
            });
        };
        if t < first - max_extrapolation_ns || t > last + max_extrapolation_ns {
            return Err(PoseError::OutOfRange {
                source_name: self.name.clone(),
                t_ns: t,
                first_ns: first,
                last_ns: last,
                max_ns: max_extrapolation_ns,
            });
        }
        if t <= first {
            return Ok(self.poses[0]);
        }
        if t >= last {
            return Ok(self.poses[self.poses.len() - 1]);
        }
        let i = self.stamps.partition_point(|&s| s <= t);
        let (t0, t1) = (self.stamps[i - 1], self.stamps[i]);
        if t1 - t0 > max_gap_ns {
            return Err(PoseError::Gap {
                source_name: self.name.clone(),
                t_ns: t,
                gap_ns: t1 - t0,
                max_ns: max_gap_ns,
            });
        }
        let a = (t - t0) as f64 / (t1 - t0) as f64;
        Ok(interpolate(&self.poses[i - 1], &self.poses[i], a))
    }

    /// The same motion seen as another body rigidly attached: `new_in_body` is the pose of the
    /// new body in the old one (T_world_new = T_world_body * T_body_new).
    pub fn rebody(&self, new_body: &str, new_in_body: &Isometry3<f64>) -> Trajectory {
        Trajectory {
            name: self.name.clone(),
            frame: self.frame.clone(),
            body: new_body.into(),
            stamps: self.stamps.clone(),
            poses: self.poses.iter().map(|p| p * new_in_body).collect(),
        }
    }

    /// Re-expressed in the frame of its own pose at `t` (that pose becomes the identity).
    pub fn anchored(
        &self,
        t: i64,
        frame: &str,
        max_extrapolation_ns: i64,
        max_gap_ns: i64,
    ) -> Result<Trajectory, PoseError> {
        let origin = self
            .at(
                t.clamp(
                    *self.stamps.first().unwrap_or(&t),
                    *self.stamps.last().unwrap_or(&t),
                ),
                max_extrapolation_ns,
                max_gap_ns,
            )?
            .inverse();
        Ok(Trajectory {
            name: self.name.clone(),
            frame: frame.into(),
            body: self.body.clone(),
            stamps: self.stamps.clone(),
            poses: self.poses.iter().map(|p| origin * p).collect(),
        })
    }

    /// Length of the path travelled, metres.
    pub fn length_m(&self) -> f64 {
        self.poses
            .windows(2)
            .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
            .sum()
    }
}

/// Linear interpolation of translation and spherical of rotation, `a` in 0..=1.
pub fn interpolate(p: &Isometry3<f64>, q: &Isometry3<f64>, a: f64) -> Isometry3<f64> {
    let t = p.translation.vector.lerp(&q.translation.vector, a);
    let r = p
        .rotation
        .try_slerp(&q.rotation, a, 1e-12)
        .unwrap_or(if a < 0.5 { p.rotation } else { q.rotation });
    Isometry3::from_parts(Translation3::from(t), r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};

    fn pose(x: f64, yaw: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    }

    #[test]
    fn interpolates_and_refuses_to_extrapolate() {
        let t = Trajectory::new(
            "t",
            "w",
            "b",
            vec![
                (0, pose(0.0, 0.0)),
                (100, pose(1.0, 1.0)),
                (1000, pose(2.0, 1.0)),
            ],
        );
        let mid = t.at(25, 10, 200).expect("inside");
        assert!((mid.translation.x - 0.25).abs() < 1e-12);
        assert!((mid.rotation.angle() - 0.25).abs() < 1e-12);
        assert!(t.at(-10, 10, 200).is_ok());
        assert!(matches!(
            t.at(-11, 10, 200),
            Err(PoseError::OutOfRange { .. })
        ));
        assert!(matches!(
            t.at(500, 10, 200),
            Err(PoseError::Gap { gap_ns: 900, .. })
        ));
        let a = t.anchored(100, "w0", 10, 1000).expect("anchored");
        assert!(a.at(100, 10, 1000).expect("pose").translation.vector.norm() < 1e-12);
    }
}
