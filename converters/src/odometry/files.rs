//! Trajectory text formats: TUM (`timestamp tx ty tz qx qy qz qw`, seconds) and KITTI poses
//! (12 floats a line, row-major 3x4, times apart).

use super::trajectory::Trajectory;
use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion};
use std::fmt::Write as _;

fn bad(file: &str, line: usize, what: impl Into<String>) -> String {
    format!("{file}, line {line}: expected {}", what.into())
}

fn numbers(text: &str, file: &str, line: usize, n: usize) -> Result<Vec<f64>, String> {
    let v: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse::<f64>).collect();
    let v = v.map_err(|_| bad(file, line, format!("{n} numbers")))?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            file,
            line,
            format!("{n} finite numbers, found {}", v.len()),
        ));
    }
    Ok(v)
}

fn seconds_to_ns(s: f64) -> i64 {
    (s * 1e9).round() as i64
}

/// Reads a TUM file (`#` comments and blank lines skipped).
pub fn read_tum(
    text: &str,
    file: &str,
    name: &str,
    frame: &str,
    body: &str,
) -> Result<Trajectory, String> {
    let mut samples = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let v = numbers(t, file, i + 1, 8)?;
        let q = Quaternion::new(v[7], v[4], v[5], v[6]);
        if (q.norm() - 1.0).abs() > 1e-3 {
            return Err(bad(
                file,
                i + 1,
                format!("a unit quaternion, found norm {:.6}", q.norm()),
            ));
        }
        samples.push((
            seconds_to_ns(v[0]),
            Isometry3::from_parts(
                Translation3::new(v[1], v[2], v[3]),
                UnitQuaternion::from_quaternion(q),
            ),
        ));
    }
    Ok(Trajectory::new(name, frame, body, samples))
}

/// Writes TUM lines; stamps in seconds with 9 decimals.
pub fn write_tum(stamps: &[i64], poses: &[Isometry3<f64>]) -> String {
    let mut out = String::new();
    for (t, p) in stamps.iter().zip(poses) {
        let q = p.rotation;
        let v = p.translation.vector;
        let _ = writeln!(
            out,
            "{}.{:09} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}",
            t.div_euclid(1_000_000_000),
            t.rem_euclid(1_000_000_000),
            v.x,
            v.y,
            v.z,
            q.i,
            q.j,
            q.k,
            q.w
        );
    }
    out
}

/// Reads KITTI poses with their times (seconds since `start_ns`, one a line).
pub fn read_kitti(
    poses: &str,
    times: &str,
    start_ns: i64,
    file: &str,
    name: &str,
    frame: &str,
    body: &str,
) -> Result<Trajectory, String> {
    let t: Vec<f64> = times
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| numbers(l, &format!("{file} times"), i + 1, 1).map(|v| v[0]))
        .collect::<Result<_, _>>()?;
    let mut samples = Vec::new();
    for (i, line) in poses
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let v = numbers(line, file, i + 1, 12)?;
        let m = Matrix3::new(v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10]);
        let stamp = *t.get(samples.len()).ok_or_else(|| {
            bad(
                file,
                i + 1,
                format!(
                    "a time for pose {} in the times file ({} times)",
                    samples.len(),
                    t.len()
                ),
            )
        })?;
        let rot = Rotation3::from_matrix(&m);
        if (rot.matrix() - m).norm() > 1e-4 {
            return Err(bad(file, i + 1, "an orthonormal rotation"));
        }
        samples.push((
            start_ns + seconds_to_ns(stamp),
            Isometry3::from_parts(
                Translation3::new(v[3], v[7], v[11]),
                UnitQuaternion::from_rotation_matrix(&rot),
            ),
        ));
    }
    if samples.len() != t.len() {
        return Err(format!(
            "{file}: expected as many poses as times, found {} poses and {} times",
            samples.len(),
            t.len()
        ));
    }
    Ok(Trajectory::new(name, frame, body, samples))
}

/// Writes KITTI poses (row-major 3x4) and their times (seconds since `start_ns`).
pub fn write_kitti(stamps: &[i64], poses: &[Isometry3<f64>], start_ns: i64) -> (String, String) {
    let mut p = String::new();
    let mut t = String::new();
    for (s, pose) in stamps.iter().zip(poses) {
        let m = pose.rotation.to_rotation_matrix();
        let r = m.matrix();
        let v = pose.translation.vector;
        let _ = writeln!(
            p,
            "{:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e} {:e}",
            r[(0, 0)],
            r[(0, 1)],
            r[(0, 2)],
            v.x,
            r[(1, 0)],
            r[(1, 1)],
            r[(1, 2)],
            v.y,
            r[(2, 0)],
            r[(2, 1)],
            r[(2, 2)],
            v.z
        );
        let _ = writeln!(t, "{:.9}", (s - start_ns) as f64 * 1e-9);
    }
    (p, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn tum_and_kitti_round_trip() {
        let poses: Vec<Isometry3<f64>> = (0..5)
            .map(|i| {
                Isometry3::from_parts(
                    Translation3::new(i as f64, -0.5 * i as f64, 0.1),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * i as f64),
                )
            })
            .collect();
        let stamps: Vec<i64> = (0..5)
            .map(|i| 1_700_000_000_000_000_000 + i * 100_000_000)
            .collect();
        let tum = read_tum(&write_tum(&stamps, &poses), "x.tum", "t", "w", "b").expect("tum");
        assert_eq!(tum.stamps, stamps);
        assert!(tum
            .poses
            .iter()
            .zip(&poses)
            .all(
                |(a, b)| (a.translation.vector - b.translation.vector).norm() < 1e-8
                    && a.rotation.angle_to(&b.rotation) < 1e-8
            ));
        let (p, t) = write_kitti(&stamps, &poses, stamps[0]);
        let k = read_kitti(&p, &t, stamps[0], "00.txt", "k", "w", "b").expect("kitti");
        assert_eq!(k.stamps, stamps);
        assert!(k
            .poses
            .iter()
            .zip(&poses)
            .all(|(a, b)| (a.translation.vector - b.translation.vector).norm() < 1e-9));
        let err = read_tum("1 2 3\n", "bad.tum", "t", "w", "b").expect_err("short line");
        assert!(
            err.contains("bad.tum, line 1") && err.contains("8 finite numbers"),
            "{err}"
        );
        let err = read_kitti(&p, "0.0\n", 0, "00.txt", "k", "w", "b").expect_err("missing times");
        assert!(err.contains("a time for pose 1"), "{err}");
    }
}
