//! End-to-end checks of a synthetic run through the public API: the schedule, the renders,
//! and that every sensor agrees with the truth and with every other sensor.

use std::collections::BTreeMap;

use irispath_synth::geodesy::geodetic_to_enu;
use irispath_synth::{
    CloudData, Frame, ImageData, OdometryData, Scenario, ScheduledSample, SensorData, SensorId,
    SynthConfig, SynthError, Truth,
};
use nalgebra::{Isometry3, Point3, Vector3};
use rayon::prelude::*;

/// Small images keep the tests fast; LiDAR densities scale down with them.
const SMALL: (u32, u32) = (256, 192);

fn scenario(seconds: f64, night: bool) -> Scenario {
    Scenario::new(&SynthConfig::new(seconds, night, SMALL)).expect("valid config")
}

fn samples(s: &Scenario, sensor: SensorId) -> Vec<ScheduledSample> {
    s.schedule()
        .into_iter()
        .filter(|x| x.sensor == sensor)
        .collect()
}

fn image(data: SensorData) -> ImageData {
    match data {
        SensorData::Image(i) => i,
        other => panic!("expected an image, got {other:?}"),
    }
}

fn cloud(data: SensorData) -> CloudData {
    match data {
        SensorData::Cloud(c) => c,
        other => panic!("expected a cloud, got {other:?}"),
    }
}

fn odometry(data: SensorData) -> OdometryData {
    match data {
        SensorData::Odometry(o) => o,
        other => panic!("expected odometry, got {other:?}"),
    }
}

fn f32_at(data: &[u8], at: usize) -> f32 {
    f32::from_le_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]])
}

/// x y z of every point of a cloud whose first three fields are float32 x y z.
fn cloud_points(c: &CloudData) -> Vec<[f32; 3]> {
    (0..c.width as usize)
        .map(|i| {
            let o = i * c.point_step as usize;
            [
                f32_at(&c.data, o),
                f32_at(&c.data, o + 4),
                f32_at(&c.data, o + 8),
            ]
        })
        .collect()
}

#[test]
fn config_errors_are_reported() {
    let bad = |seconds, size| Scenario::new(&SynthConfig::new(seconds, false, size)).err();
    assert!(matches!(
        bad(0.0, SMALL),
        Some(SynthError::BadDuration { .. })
    ));
    assert!(matches!(
        bad(3601.0, SMALL),
        Some(SynthError::BadDuration { .. })
    ));
    assert!(matches!(
        bad(f64::NAN, SMALL),
        Some(SynthError::BadDuration { .. })
    ));
    assert!(matches!(
        bad(1.0, (8, 8)),
        Some(SynthError::BadImageSize { .. })
    ));
    assert!(matches!(
        bad(1.0, (9000, 600)),
        Some(SynthError::BadImageSize { .. })
    ));
    assert!(bad(1.0, (16, 16)).is_none());
}

#[test]
fn start_times_are_the_ist_sessions() {
    assert_eq!(
        scenario(1.0, false).start_unix_ns(),
        1_710_391_330_000_000_000
    );
    assert_eq!(
        scenario(1.0, true).start_unix_ns(),
        1_710_425_530_000_000_000
    );
}

#[test]
fn schedule_is_sorted_with_the_rig_rates_and_latencies() {
    let s = scenario(5.0, false);
    let all = s.schedule();
    for pair in all.windows(2) {
        let key = |x: &ScheduledSample| (x.log_time_ns, x.sensor, x.seq);
        assert!(key(&pair[0]) < key(&pair[1]), "{pair:?}");
    }
    let mut by_sensor: BTreeMap<SensorId, Vec<ScheduledSample>> = BTreeMap::new();
    for x in &all {
        by_sensor.entry(x.sensor).or_default().push(*x);
    }
    let count = |id| by_sensor.get(&id).map_or(0, Vec::len);
    assert_eq!(count(SensorId::Rgb), 50);
    assert_eq!(count(SensorId::RgbInfo), 50);
    assert_eq!(count(SensorId::Ir), 150, "IR runs at 3x the RGB rate");
    assert_eq!(count(SensorId::Imu), 2000, "IMU at 400 Hz");
    assert_eq!(count(SensorId::Velodyne), 50);
    assert_eq!(count(SensorId::Mid360), 50);
    assert_eq!(count(SensorId::Hap), 50);
    assert_eq!(count(SensorId::Gnss), 50);
    assert_eq!(count(SensorId::Wheel), 250);
    assert_eq!(count(SensorId::TfStatic), 1);
    assert!(count(SensorId::FastLio2) >= 48 && count(SensorId::LioSam) == 50);
    for (sensor, list) in &by_sensor {
        for (i, x) in list.iter().enumerate() {
            assert_eq!(x.seq as usize, i, "{sensor:?} seq");
            assert!(x.stamp_ns >= s.start_unix_ns() && x.stamp_ns < s.end_unix_ns());
            let latency = x.log_time_ns - x.stamp_ns;
            let (lo, hi) = match sensor {
                SensorId::Rgb | SensorId::RgbInfo => (8_000_000, 20_000_000),
                SensorId::Ir | SensorId::IrInfo => (8_000_000, 20_000_000),
                SensorId::Velodyne | SensorId::Mid360 | SensorId::Hap => (104_000_000, 116_000_000),
                SensorId::Imu => (1_000_000, 3_000_000),
                _ => (0, 200_000_000),
            };
            assert!((lo..=hi).contains(&latency), "{sensor:?} latency {latency}");
        }
    }
    let rgb = &by_sensor[&SensorId::Rgb];
    let info = &by_sensor[&SensorId::RgbInfo];
    assert!(rgb.iter().zip(info).all(|(a, b)| a.stamp_ns == b.stamp_ns));
    let ir = &by_sensor[&SensorId::Ir];
    for r in rgb {
        let nearest = ir
            .iter()
            .map(|i| i.stamp_ns.abs_diff(r.stamp_ns))
            .min()
            .unwrap_or(0);
        assert!(
            (1_000_000..=10_000_000).contains(&nearest),
            "IR is not aligned with RGB"
        );
    }
    let latencies: Vec<u64> = rgb.iter().map(|x| x.log_time_ns - x.stamp_ns).collect();
    assert!(
        latencies.iter().any(|&l| l != latencies[0]),
        "latency has jitter"
    );
}

#[test]
fn renders_are_deterministic_across_instances_and_threads() {
    let cfg = SynthConfig::new(1.0, true, SMALL);
    let (a, b) = (
        Scenario::new(&cfg).expect("a"),
        Scenario::new(&cfg).expect("b"),
    );
    let mut picks: Vec<ScheduledSample> = Vec::new();
    for sensor in SensorId::ALL {
        picks.extend(samples(&a, sensor).into_iter().take(2));
    }
    let serial: Vec<SensorData> = picks.iter().map(|x| a.render(x)).collect();
    let parallel: Vec<SensorData> = picks.par_iter().rev().map(|x| b.render(x)).collect();
    for (x, (p, q)) in picks.iter().zip(serial.iter().zip(parallel.iter().rev())) {
        assert_eq!(p, q, "{:?} {}", x.sensor, x.seq);
    }
    // A different seed is a different run.
    let mut other = cfg.clone();
    other.seed ^= 1;
    let c = Scenario::new(&other).expect("c");
    let rgb = samples(&a, SensorId::Rgb)[0];
    assert_ne!(a.render(&rgb), c.render(&rgb));
}

#[test]
fn images_have_their_sizes_encodings_and_steps() {
    let s = scenario(0.5, false);
    let rgb = image(s.render(&samples(&s, SensorId::Rgb)[0]));
    assert_eq!((rgb.width, rgb.height, rgb.encoding), (256, 192, "rgb8"));
    assert_eq!(rgb.step, 3 * 256);
    assert_eq!(rgb.data.len(), (rgb.step * rgb.height) as usize);
    assert_eq!(rgb.frame_id, "rgb_camera_optical");
    let ir = image(s.render(&samples(&s, SensorId::Ir)[0]));
    assert_eq!((ir.width, ir.height), s.config().ir_size());
    assert_eq!((ir.encoding, ir.step), ("mono16", 2 * ir.width));
    assert_eq!(ir.data.len(), (ir.step * ir.height) as usize);
    let counts: Vec<u16> = ir
        .data
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    assert!(counts.iter().all(|&c| (15_000..35_000).contains(&c)));
    match s.render(&samples(&s, SensorId::IrInfo)[0]) {
        SensorData::CameraInfo(info) => {
            assert_eq!((info.width, info.height), (ir.width, ir.height));
            assert_eq!(info.distortion_model, "plumb_bob");
            assert!(info.d.iter().all(|&d| d != 0.0) && info.d.len() == 5);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn night_rgb_is_dark_and_night_rocks_are_warmer_than_grass() {
    let mean = |d: &[u8]| d.iter().map(|&v| f64::from(v)).sum::<f64>() / d.len() as f64;
    let day = scenario(0.3, false);
    let night = scenario(0.3, true);
    let pick = |s: &Scenario| samples(s, SensorId::Rgb)[0];
    let (d, n) = (
        image(day.render(&pick(&day))),
        image(night.render(&pick(&night))),
    );
    assert!(mean(&d.data) > 100.0, "day mean {}", mean(&d.data));
    assert!(mean(&n.data) < 20.0, "night mean {}", mean(&n.data));

    // Thermal: mean counts per class over several IR frames of a night run.
    let s = scenario(20.0, true);
    let by_name = |name: &str| {
        s.world()
            .classes()
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.id.0)
    };
    let (rocks, grass) = (by_name("rocks"), by_name("grass"));
    let mut sums: BTreeMap<u8, (f64, usize)> = BTreeMap::new();
    for x in samples(&s, SensorId::Ir).iter().step_by(30) {
        let img = image(s.render(x));
        let classes = s.class_image(SensorId::Ir, x.stamp_ns).expect("ir classes");
        for (px, class) in img.data.chunks_exact(2).zip(&classes.classes) {
            let e = sums.entry(*class).or_default();
            e.0 += f64::from(u16::from_le_bytes([px[0], px[1]]));
            e.1 += 1;
        }
    }
    let avg = |c: Option<u8>| c.and_then(|c| sums.get(&c)).map(|(s, n)| s / *n as f64);
    let (r, g) = (avg(rocks), avg(grass));
    assert!(r.is_some() && g.is_some(), "both classes seen: {sums:?}");
    assert!(r > g, "rocks {r:?} grass {g:?}");
}

#[test]
fn scenario_is_shareable_across_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Scenario>();
}

#[test]
fn class_images_show_the_class_of_each_pixel_ground_point() {
    let s = scenario(1.0, false);
    let t = s.start_unix_ns() + 700_000_000;
    for (camera, frame, model) in [
        (SensorId::Rgb, Frame::RgbCameraOptical, &s.rig().rgb_camera),
        (SensorId::Ir, Frame::IrCameraOptical, &s.rig().ir_camera),
    ] {
        let classes = s.class_image(camera, t).expect("camera");
        let cam = pose(&s, frame, t);
        let (mut same, mut ground, mut sky) = (0, 0, 0);
        for v in 0..model.height {
            for u in 0..model.width {
                let c = classes.get(u, v).expect("in the image");
                let ray = cam.rotation * model.ray(f64::from(u), f64::from(v));
                if ray.z >= 0.0 {
                    assert_eq!(c, irispath_synth::sensors::SKY_CLASS);
                    sky += 1;
                    continue;
                }
                let p = cam.translation.vector + ray * (-cam.translation.z / ray.z);
                if (p - cam.translation.vector).norm() > 30.0 {
                    continue; // far pixels: single-precision positions differ by centimetres
                }
                ground += 1;
                if s.world().class_at(p.x, p.y).0 == c {
                    same += 1;
                }
            }
        }
        assert!(ground > 1000);
        assert!(
            same as f64 >= 0.999 * ground as f64,
            "{camera:?}: {same} of {ground}"
        );
        if camera == SensorId::Ir {
            assert!(sky > 0, "the IR camera sees the sky above the horizon");
        }
    }
}

/// World pose of a frame at a time.
fn pose(s: &Scenario, frame: Frame, t_ns: u64) -> Isometry3<f64> {
    s.frame_pose_world(frame, t_ns)
}

#[test]
fn a_known_ground_point_projects_onto_the_principal_point() {
    let s = scenario(1.0, false);
    let t = s.start_unix_ns() + 300_000_000;
    for frame in [Frame::IrCameraOptical, Frame::RgbCameraOptical] {
        let cam = pose(&s, frame, t);
        let model = if frame == Frame::IrCameraOptical {
            &s.rig().ir_camera
        } else {
            &s.rig().rgb_camera
        };
        // The optical axis meets the ground at height / tan(pitch) ahead of the camera.
        let axis = cam.rotation * Vector3::z();
        let pitch = (-axis.z).asin();
        let expected_pitch = if frame == Frame::IrCameraOptical {
            12.0
        } else {
            28.0
        };
        assert!((pitch.to_degrees() - expected_pitch).abs() < 1e-6);
        let ahead = cam.translation.z / pitch.tan();
        let heading = Vector3::new(axis.x, axis.y, 0.0).normalize();
        let ground = cam.translation.vector + heading * ahead - Vector3::z() * cam.translation.z;
        assert!(ground.z.abs() < 1e-9);
        let in_cam = cam.inverse() * Point3::from(ground);
        let (u, v) = model.project(&in_cam.coords).expect("in front");
        assert!(
            (u - model.cx).abs() < 1e-6 && (v - model.cy).abs() < 1e-6,
            "{u} {v}"
        );
        // The pixel's ray (undistorted) comes back to the same point.
        let ray = cam.rotation * model.ray(u, v);
        let back = cam.translation.vector + ray * (-cam.translation.z / ray.z);
        assert!((back - ground).norm() < 1e-6);
    }
    // IR camera about 1 m above the ground, looking about 4.7 m ahead.
    let ir = pose(&s, Frame::IrCameraOptical, t);
    assert!((ir.translation.z - 1.0).abs() < 1e-9);
}

/// Fraction of LiDAR ground points within 12 m of the camera (where a pixel is much smaller
/// than a terrain patch) whose class, seen by `camera` at `cam_stamp` at one of the pixels
/// around the projection, equals the world's class at the point; and how many were checked.
fn class_agreement(
    s: &Scenario,
    world_points: &[Vector3<f64>],
    camera: SensorId,
    cam_stamp: u64,
) -> (f64, usize) {
    let (frame, model) = match camera {
        SensorId::Rgb => (Frame::RgbCameraOptical, &s.rig().rgb_camera),
        _ => (Frame::IrCameraOptical, &s.rig().ir_camera),
    };
    let classes = s.class_image(camera, cam_stamp).expect("camera");
    let cam_pose = pose(s, frame, cam_stamp);
    let cam = cam_pose.inverse();
    let (mut same, mut seen) = (0, 0);
    for p in world_points {
        if (p - cam_pose.translation.vector).xy().norm() > 12.0 {
            continue;
        }
        let q = cam * Point3::from(*p);
        let Some((u, v)) = model.project(&q.coords) else {
            continue;
        };
        if !model.contains(u, v) {
            continue;
        }
        // The pixels around the projected point (pixel centres at integers): far pixels
        // stretch over decimetres of ground, so the border can pass between them.
        let truth = s.world().class_at(p.x, p.y).0;
        let (u0, v0) = (u.floor().max(0.0) as u32, v.floor().max(0.0) as u32);
        let around = [(u0, v0), (u0 + 1, v0), (u0, v0 + 1), (u0 + 1, v0 + 1)];
        seen += 1;
        if around
            .iter()
            .any(|&(a, b)| classes.get(a, b) == Some(truth))
        {
            same += 1;
        }
    }
    (same as f64 / seen.max(1) as f64, seen)
}

#[test]
fn lidar_ground_points_land_on_pixels_of_the_same_class() {
    let s = scenario(3.0, false);
    let scan_of = |sensor| samples(&s, sensor)[12];
    let cam_near = |sensor: SensorId, t: u64| {
        samples(&s, sensor)
            .into_iter()
            .min_by_key(|x| x.stamp_ns.abs_diff(t))
            .map(|x| x.stamp_ns)
            .expect("camera sample")
    };

    // Velodyne: sensor frame at each column's firing time (`time` field).
    let v = scan_of(SensorId::Velodyne);
    let c = cloud(s.render(&v));
    assert_eq!(c.point_step, 22);
    let mut velodyne_world = Vec::new();
    for i in 0..c.width as usize {
        let o = i * 22;
        let p = Vector3::new(
            f64::from(f32_at(&c.data, o)),
            f64::from(f32_at(&c.data, o + 4)),
            f64::from(f32_at(&c.data, o + 8)),
        );
        let t = f64::from(f32_at(&c.data, o + 18));
        let at = v.stamp_ns + (t * 1e9).round() as u64;
        let w = pose(&s, Frame::Velodyne, at) * Point3::from(p);
        assert!(w.z.abs() < 0.05, "velodyne point off the ground: {}", w.z);
        velodyne_world.push(w.coords);
    }

    // Mid360: offset_time from the timebase.
    let m = samples(&s, SensorId::Mid360)[12];
    let SensorData::Livox(scan) = s.render(&m) else {
        panic!("mid360")
    };
    let mid_world: Vec<Vector3<f64>> = scan
        .points
        .iter()
        .map(|p| {
            let at = scan.timebase_ns + u64::from(p.offset_time);
            let q = Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z));
            (pose(&s, Frame::LivoxMid360, at) * q).coords
        })
        .collect();
    assert!(mid_world.iter().all(|p| p.z.abs() < 0.1));

    // HAP: absolute timestamp field.
    let h = samples(&s, SensorId::Hap)[12];
    let hc = cloud(s.render(&h));
    assert_eq!(hc.point_step, 26);
    let hap_world: Vec<Vector3<f64>> = (0..hc.width as usize)
        .map(|i| {
            let o = i * 26;
            let mut ts = [0u8; 8];
            ts.copy_from_slice(&hc.data[o + 18..o + 26]);
            let at = (f64::from_le_bytes(ts) * 1e9).round() as u64;
            let q = Point3::new(
                f64::from(f32_at(&hc.data, o)),
                f64::from(f32_at(&hc.data, o + 4)),
                f64::from(f32_at(&hc.data, o + 8)),
            );
            (pose(&s, Frame::LivoxHap, at) * q).coords
        })
        .collect();
    assert!(hap_world.iter().all(|p| p.z.abs() < 0.1));

    for (name, points, t) in [
        ("velodyne", &velodyne_world, v.stamp_ns),
        ("mid360", &mid_world, m.stamp_ns),
        ("hap", &hap_world, h.stamp_ns),
    ] {
        for camera in [SensorId::Rgb, SensorId::Ir] {
            let (fraction, seen) = class_agreement(&s, points, camera, cam_near(camera, t));
            assert!(
                seen > 50,
                "{name} -> {camera:?}: only {seen} points on the image"
            );
            assert!(
                fraction > 0.99,
                "{name} -> {camera:?}: {fraction} of {seen} agree"
            );
        }
    }
}

#[test]
fn lidar_layouts_rings_and_times() {
    let s = scenario(0.5, false);
    let v = cloud(s.render(&samples(&s, SensorId::Velodyne)[0]));
    let names: Vec<(&str, u32, u8)> = v
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.offset, f.datatype))
        .collect();
    assert_eq!(
        names,
        [
            ("x", 0, 7),
            ("y", 4, 7),
            ("z", 8, 7),
            ("intensity", 12, 7),
            ("ring", 16, 4),
            ("time", 18, 7)
        ]
    );
    assert_eq!(v.data.len(), (v.width * v.point_step) as usize);
    assert_eq!((v.height, v.frame_id.as_str()), (1, "velodyne"));
    let elevations = &s.rig().velodyne_spec.elevations_deg;
    let mut rings = std::collections::BTreeSet::new();
    for (i, p) in cloud_points(&v).iter().enumerate() {
        let o = i * 22;
        let ring = u16::from_le_bytes([v.data[o + 16], v.data[o + 17]]);
        let time = f32_at(&v.data, o + 18);
        let intensity = f32_at(&v.data, o + 12);
        let range = (p[0].powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
        assert!((0.0..0.1).contains(&time));
        assert!((0.0..=255.0).contains(&intensity));
        assert!((1.0..=100.1).contains(&range), "range {range}");
        let elevation = f64::from((p[2] / range).asin().to_degrees());
        assert!((elevation - elevations[usize::from(ring)]).abs() < 0.05);
        rings.insert(ring);
    }
    assert!(rings.len() >= 15, "rings below the horizon: {rings:?}");
    assert!(rings.iter().all(|&r| elevations[usize::from(r)] < 0.0));

    let SensorData::Livox(m) = s.render(&samples(&s, SensorId::Mid360)[0]) else {
        panic!("mid360")
    };
    assert!(m.points.len() > 200, "{}", m.points.len());
    assert!(m
        .points
        .iter()
        .all(|p| p.offset_time < 100_000_000 && p.line < 4 && p.tag == 0));
    assert!(m
        .points
        .windows(2)
        .all(|w| w[0].offset_time <= w[1].offset_time));

    let h = cloud(s.render(&samples(&s, SensorId::Hap)[0]));
    let hap_stamp = samples(&s, SensorId::Hap)[0].stamp_ns as f64 * 1e-9;
    assert!(h.width > 200);
    for i in 0..h.width as usize {
        let o = i * 26;
        let p = [f32_at(&h.data, o), f32_at(&h.data, o + 4)];
        let azimuth = f64::from(p[1].atan2(p[0]).to_degrees());
        assert!(azimuth.abs() <= 60.01, "azimuth {azimuth}");
        let mut ts = [0u8; 8];
        ts.copy_from_slice(&h.data[o + 18..o + 26]);
        let dt = f64::from_le_bytes(ts) - hap_stamp;
        assert!((0.0..0.1).contains(&dt), "{dt}");
        assert!(h.data[o + 17] < 6);
    }
}

#[test]
fn imu_vertical_power_ranks_terrain_classes() {
    let s = Scenario::new(&SynthConfig::new(30.0, false, (64, 48))).expect("run");
    let imu = samples(&s, SensorId::Imu);
    let readings: Vec<(u64, Vector3<f64>, Vector3<f64>)> = imu
        .iter()
        .map(|x| match s.render(x) {
            SensorData::Imu(d) => (x.stamp_ns, d.linear_acceleration, d.angular_velocity),
            other => panic!("{other:?}"),
        })
        .collect();
    // Level on average: the specific force is gravity up.
    let mean_z = readings.iter().map(|r| r.1.z).sum::<f64>() / readings.len() as f64;
    assert!((mean_z - 9.81).abs() < 0.05, "mean z {mean_z}");
    // The yaw rate is the route's.
    let mut yaw_err = 0.0;
    for r in &readings {
        yaw_err += (r.2.z - s.trajectory().state_at(r.0).angular_velocity_body.z).abs();
    }
    assert!(yaw_err / (readings.len() as f64) < 0.05);

    // 0.25 s windows spent on a single class.
    const WINDOW: usize = 100;
    let mut power: BTreeMap<u8, (f64, usize)> = BTreeMap::new();
    for w in readings.chunks_exact(WINDOW) {
        let classes: Vec<u8> = w
            .iter()
            .step_by(10)
            .map(|r| {
                let p = s.trajectory().pose_at(r.0).translation.vector;
                s.world().class_at(p.x, p.y).0
            })
            .collect();
        if classes.iter().any(|&c| c != classes[0]) {
            continue;
        }
        let mean = w.iter().map(|r| r.1.z).sum::<f64>() / WINDOW as f64;
        let p = w.iter().map(|r| (r.1.z - mean).powi(2)).sum::<f64>() / WINDOW as f64;
        let e = power.entry(classes[0]).or_default();
        e.0 += p;
        e.1 += 1;
    }
    let mut classes = s.world().classes().to_vec();
    classes.sort_by(|a, b| a.vibration_rms.total_cmp(&b.vibration_rms));
    let powers: Vec<f64> = classes
        .iter()
        .map(|c| {
            let (sum, n) = power.get(&c.id.0).copied().unwrap_or((0.0, 0));
            assert!(n > 0, "no window on {}", c.name);
            sum / n as f64
        })
        .collect();
    for (pair, names) in powers.windows(2).zip(classes.windows(2)) {
        assert!(
            pair[1] > pair[0],
            "{} ({}) should shake more than {} ({})",
            names[1].name,
            pair[1],
            names[0].name,
            pair[0]
        );
    }
    // The power is about the class RMS squared (speed gain 0.8..1.2).
    for (p, c) in powers.iter().zip(&classes) {
        let ratio = p.sqrt() / c.vibration_rms;
        assert!((0.6..1.5).contains(&ratio), "{}: {ratio}", c.name);
    }
}

#[test]
fn gnss_fixes_are_the_antenna_within_rtk_noise() {
    let s = scenario(10.0, false);
    let origin = s.world().origin();
    let mut sq = 0.0;
    let fixes = samples(&s, SensorId::Gnss);
    for x in &fixes {
        let SensorData::Fix(f) = s.render(x) else {
            panic!("fix")
        };
        assert_eq!((f.status, f.position_covariance_type), (2, 2));
        let p = irispath_synth::geodesy::GeoPoint {
            latitude_deg: f.latitude,
            longitude_deg: f.longitude,
            altitude_m: f.altitude,
        };
        let enu = geodetic_to_enu(&origin, &p);
        let antenna = pose(&s, Frame::GnssLink, x.stamp_ns).translation.vector;
        let err = enu - antenna;
        assert!(err.xy().norm() < 0.1 && err.z.abs() < 0.15, "{err:?}");
        sq += err.x * err.x + err.y * err.y;
    }
    let rms = (sq / (2 * fixes.len()) as f64).sqrt();
    assert!((0.01..0.035).contains(&rms), "horizontal rms {rms}");
    // The lever arm is applied: the antenna is 1.5 m above the ground.
    let antenna = pose(&s, Frame::GnssLink, fixes[0].stamp_ns)
        .translation
        .vector;
    assert!((antenna.z - 1.5).abs() < 1e-9);
}

/// Rotation angle between two isometries' rotations, radians.
fn angle(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    (a.rotation.inverse() * b.rotation).angle()
}

#[test]
fn odometry_sources_stay_within_their_stated_noise_and_drift() {
    let s = scenario(20.0, false);
    let noise = s.odometry_noise();
    let start = s.start_unix_ns();
    let traj = s.trajectory();
    let relative = |frame: Frame, t: u64| pose(&s, frame, start).inverse() * pose(&s, frame, t);

    let wheel = &noise.wheel;
    for x in samples(&s, SensorId::Wheel).iter().step_by(5) {
        let o = odometry(s.render(x));
        assert_eq!(
            (o.frame_id.as_str(), o.child_frame_id.as_str()),
            ("odom", "base_link")
        );
        let truth = relative(Frame::BaseLink, x.stamp_ns);
        let tau = (x.stamp_ns - start) as f64 * 1e-9;
        let yaw_err = (truth.rotation.inverse() * o.pose.rotation)
            .euler_angles()
            .2;
        assert!((yaw_err - wheel.yaw_drift_rad_per_s * tau).abs() < 1e-6);
        let dist = traj.state_at(x.stamp_ns).distance_m;
        let bound = wheel.scale_error * dist + wheel.yaw_drift_rad_per_s * tau * dist + 0.01;
        let err = (o.pose.translation.vector - truth.translation.vector).norm();
        assert!(err <= bound, "wheel {err} > {bound} at {tau}");
        let v = traj.state_at(x.stamp_ns).speed * (1.0 + wheel.scale_error);
        assert!((o.linear_velocity.x - v).abs() < 5.0 * wheel.linear_velocity_sigma);
    }
    // The wheel odometry does drift (it is no copy of the truth).
    let last = samples(&s, SensorId::Wheel).last().copied().expect("wheel");
    let o = odometry(s.render(&last));
    let truth = relative(Frame::BaseLink, last.stamp_ns);
    assert!((o.pose.translation.vector - truth.translation.vector).norm() > 0.1);

    let check_lio = |sensor, frame, n: &irispath_synth::sensors::OdometryNoise| {
        let k = 5.0 * 3f64.sqrt();
        for x in samples(&s, sensor) {
            let o = odometry(s.render(&x));
            assert_eq!(o.frame_id, n.frame_id);
            let truth = relative(frame, x.stamp_ns);
            let tau = (x.stamp_ns - start) as f64 * 1e-9;
            let dist = traj.state_at(x.stamp_ns).distance_m;
            let yaw_drift = n.yaw_drift_rad_per_s * tau;
            let bound = n.drift_per_m * dist
                + yaw_drift * truth.translation.vector.norm()
                + k * n.position_sigma_m;
            let err = (o.pose.translation.vector - truth.translation.vector).norm();
            assert!(err <= bound, "{sensor:?} {err} > {bound}");
            let rot = angle(&o.pose, &truth);
            assert!(
                rot <= yaw_drift + k * n.rotation_sigma_rad,
                "{sensor:?} rotation {rot}"
            );
        }
    };
    check_lio(SensorId::FastLio2, Frame::ImuLink, &noise.fastlio2);
    check_lio(SensorId::LioSam, Frame::Velodyne, &noise.liosam);
}

#[test]
fn tf_static_carries_every_extrinsic_once() {
    let s = scenario(1.0, false);
    let tf = samples(&s, SensorId::TfStatic);
    assert_eq!(tf.len(), 1);
    assert_eq!(tf[0].stamp_ns, s.start_unix_ns());
    let SensorData::TfStatic(list) = s.render(&tf[0]) else {
        panic!("tf")
    };
    assert_eq!(list.len(), 7);
    for t in &list {
        assert_eq!(t.parent, "base_link");
        let frame = Frame::from_name(&t.child).expect("known frame");
        assert_eq!(t.transform, s.rig().extrinsic(frame));
    }
}

#[test]
fn route_crosses_every_class_in_twenty_seconds() {
    let s = scenario(20.0, false);
    let truth = s.truth();
    let mut seen = vec![0usize; s.world().classes().len()];
    for p in &truth.trajectory.samples {
        seen[usize::from(p.class)] += 1;
        assert!((0.45..=3.05).contains(&p.speed), "speed {}", p.speed);
    }
    assert!(seen.iter().all(|&n| n >= 100), "{seen:?}");
    // The first seconds already cross several classes.
    let first: std::collections::BTreeSet<u8> = truth.trajectory.samples[..400]
        .iter()
        .map(|p| p.class)
        .collect();
    assert!(first.len() >= 2, "{first:?}");
}

#[test]
fn truth_is_small_serialisable_and_rebuilds_the_scenario() {
    let s = scenario(20.0, false);
    let truth = s.truth();
    let json = serde_json::to_string(&truth).expect("json");
    assert!(json.len() < 700_000, "truth is {} bytes", json.len());
    let back: Truth = serde_json::from_str(&json).expect("parse");
    assert_eq!(back.config, *s.config());
    assert_eq!(back.frames.len(), 7);
    assert_eq!(back.trajectory.samples.len(), 2001);
    assert_eq!(back.streams.len(), SensorId::ALL.len());
    let rebuilt = Scenario::from_truth(&back).expect("rebuilt");
    let x = samples(&s, SensorId::Rgb)[17];
    assert_eq!(s.render(&x), rebuilt.render(&x));
    // The class grid is the layout's class at each cell centre.
    let g = &back.terrain.grid;
    for (r, row) in g.rows.iter().enumerate().step_by(7) {
        for (c, ch) in row.chars().enumerate().step_by(5) {
            let x = g.origin[0] + (c as f64 + 0.5) * g.cell_m;
            let y = g.origin[1] + (r as f64 + 0.5) * g.cell_m;
            assert_eq!(ch.to_digit(10), Some(u32::from(s.world().class_at(x, y).0)));
        }
    }
    // Trajectory samples are the state of the route.
    let p = &back.trajectory.samples[1234];
    let st = s.trajectory().state_at(p.t_ns);
    assert!((Vector3::from(p.position) - st.pose.translation.vector).norm() < 1e-5);
}

/// Render timings at full size; run with
/// `cargo test --release -p irispath-synth -- --ignored --nocapture`.
#[test]
#[ignore]
fn full_size_render_timings() {
    let s = Scenario::new(&SynthConfig::new(2.0, false, (2048, 1536))).expect("full size");
    let time = |sensor: SensorId| {
        let x = samples(&s, sensor)[5];
        let _ = s.render(&x); // warm-up (ray tables, textures)
        let mut best = f64::INFINITY;
        for k in 0..5 {
            let y = samples(&s, sensor)[6 + k];
            let t0 = std::time::Instant::now();
            let _ = s.render(&y);
            best = best.min(t0.elapsed().as_secs_f64());
        }
        best
    };
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    for sensor in [
        SensorId::Rgb,
        SensorId::Ir,
        SensorId::Velodyne,
        SensorId::Mid360,
        SensorId::Hap,
    ] {
        let one = single.install(|| time(sensor));
        let all = time(sensor);
        println!(
            "{sensor:?}: {:.1} ms on one thread, {:.1} ms on {} threads",
            one * 1e3,
            all * 1e3,
            rayon::current_num_threads()
        );
    }
}

#[test]
fn a_window_has_a_class_only_where_enough_of_its_pixels_share_one_and_none_is_sky() {
    use irispath_synth::sensors::SKY_CLASS;
    use irispath_synth::ClassImage;
    // 4 x 4: left half class 1, right half class 2, the top right pixel sky.
    let mut classes = vec![1u8, 1, 2, 2, 1, 1, 2, 2, 1, 1, 2, 2, 1, 1, 2, 2];
    let image = ClassImage {
        width: 4,
        height: 4,
        classes: classes.clone(),
    };
    assert_eq!(image.window_class(0, 0, 2, 1.0), Some(1));
    assert_eq!(image.window_class(2, 2, 2, 1.0), Some(2));
    assert_eq!(image.window_class(1, 0, 2, 1.0), None, "half and half");
    assert_eq!(
        image.window_class(1, 0, 2, 0.5),
        Some(1),
        "a tie goes to the lower class"
    );
    assert_eq!(image.window_class(0, 0, 4, 0.5), Some(1));
    assert_eq!(image.window_class(0, 0, 3, 0.6), Some(1), "6 of 9");
    assert_eq!(image.window_class(0, 0, 3, 0.7), None);
    assert_eq!(image.window_class(2, 2, 3, 0.1), None, "past the edge");
    assert_eq!(image.window_class(u32::MAX, 0, 2, 0.1), None);
    assert_eq!(image.window_class(0, 0, 0, 0.1), None);
    classes[3] = SKY_CLASS;
    let image = ClassImage {
        width: 4,
        height: 4,
        classes,
    };
    assert_eq!(image.window_class(2, 0, 2, 0.5), None, "a sky pixel");
    assert_eq!(image.window_class(2, 1, 2, 1.0), Some(2));
}
