//! Loading an odometry source as vehicle poses: FastLIO2 / LIO-SAM / wheel (`nav_msgs/Odometry`
//! of their body frame), GNSS (fixes of the antenna, lever arm removed with the IMU heading),
//! and trajectory files; converted to base_link through the extrinsic graph.

use super::files::{read_kitti, read_tum};
use super::geodesy::EnuFrame;
use super::trajectory::Trajectory;
use crate::run::manifest::TrajectoryFormat;
use crate::run::{Run, RunError};
use irispath_calib::Calibration;
use irispath_ingest::codec::decode;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::{ImuView, MessageView, NavSatFixView, OdometryView};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

/// An odometry source of a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum OdometrySource {
    Fastlio2,
    Liosam,
    Wheel,
    Gnss,
    /// An `[[odometry.files]]` entry, by name.
    File(String),
}

impl OdometrySource {
    /// Parses `fastlio2 | liosam | wheel | gnss | <file name>`.
    pub fn parse(s: &str) -> OdometrySource {
        match s {
            "fastlio2" => OdometrySource::Fastlio2,
            "liosam" => OdometrySource::Liosam,
            "wheel" => OdometrySource::Wheel,
            "gnss" => OdometrySource::Gnss,
            other => OdometrySource::File(other.into()),
        }
    }

    /// The name used in reports and pose files.
    pub fn name(&self) -> String {
        match self {
            OdometrySource::Fastlio2 => "fastlio2".into(),
            OdometrySource::Liosam => "liosam".into(),
            OdometrySource::Wheel => "wheel".into(),
            OdometrySource::Gnss => "gnss".into(),
            OdometrySource::File(n) => n.clone(),
        }
    }
}

fn iso(p: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

fn data_err(run: &Run, what: String) -> RunError {
    RunError::Data(format!("{}: {what}", run.manifest.path.display()))
}

/// Decodes every message of a role into a view, with its header stamp.
pub(crate) fn role_views<V: for<'a> MessageView<'a> + 'static>(
    run: &Run,
    role: SensorRole,
) -> Result<Vec<V>, RunError> {
    let rt = run.role(role)?;
    let mut out = Vec::new();
    for m in run.recording.messages(Some(&rt.connections)) {
        let m = m?;
        let schema = m
            .connection
            .schema
            .as_ref()
            .map_err(|e| data_err(run, format!("{}: {e}", rt.topic)))?;
        let value = decode(schema, &m.data, m.connection.info.encoding)
            .map_err(|e| data_err(run, format!("{} at {}: {e}", rt.topic, m.place)))?;
        out.push(
            V::from_value(schema, &value)
                .map_err(|e| data_err(run, format!("{}: {e}", rt.topic)))?,
        );
    }
    Ok(out)
}

/// The pose of the vehicle frame in `body` from the calibration, or an error naming the link.
pub(crate) fn vehicle_in(
    cal: &Calibration,
    vehicle: &str,
    body: &str,
) -> Result<Isometry3<f64>, RunError> {
    if vehicle == body {
        return Ok(Isometry3::identity());
    }
    cal.graph.pose(vehicle, body).map_err(|e| {
        RunError::Data(format!(
            "odometry body `{body}` to vehicle `{vehicle}`: {e}"
        ))
    })
}

fn odometry_role(
    run: &Run,
    cal: &Calibration,
    role: SensorRole,
    name: &str,
    default_body: &str,
) -> Result<Trajectory, RunError> {
    let msgs: Vec<OdometryView> = role_views(run, role)?;
    let first = msgs
        .first()
        .ok_or_else(|| data_err(run, format!("no {} odometry messages", role.name())))?;
    // The child frame when the calibration knows it, else the manifest's body frame.
    let body = if cal.graph.frames().contains(&first.child_frame_id) {
        first.child_frame_id.clone()
    } else {
        default_body.to_string()
    };
    let frame = first.header.frame_id.clone();
    let samples = msgs
        .iter()
        .map(|m| (m.header.stamp_ns, iso(m.position, m.orientation)))
        .collect();
    let t = Trajectory::new(name, &frame, &body, samples);
    let vehicle = &run.manifest.odometry.frames.vehicle;
    Ok(t.rebody(vehicle, &vehicle_in(cal, vehicle, &body)?))
}

fn gnss(run: &Run, cal: &Calibration) -> Result<Trajectory, RunError> {
    gnss_in_enu(run, cal).map(|(t, _)| t)
}

/// Vehicle poses from GNSS in the ENU frame of the first valid fix, and that frame.
pub(crate) fn gnss_in_enu(
    run: &Run,
    cal: &Calibration,
) -> Result<(Trajectory, EnuFrame), RunError> {
    let frames = &run.manifest.odometry.frames;
    let fixes: Vec<NavSatFixView> = role_views(run, SensorRole::Gnss)?;
    let imu: Vec<ImuView> = role_views(run, SensorRole::Imu)?;
    let first = fixes
        .iter()
        .find(|f| f.status >= 0)
        .ok_or_else(|| data_err(run, "no GNSS fix with status >= 0".into()))?;
    let enu = EnuFrame::new(first.latitude, first.longitude, first.altitude);
    let imu_t = Trajectory::new(
        "imu",
        "enu",
        &frames.imu,
        imu.iter()
            .map(|m| (m.header.stamp_ns, iso([0.0; 3], m.orientation)))
            .collect(),
    );
    // Orientation of the vehicle in ENU from the IMU; antenna lever arm in the vehicle frame.
    let vehicle_in_imu = vehicle_in(cal, &frames.vehicle, &frames.imu)?;
    let antenna_in_vehicle = cal
        .graph
        .pose(&frames.gnss_antenna, &frames.vehicle)
        .map_err(|e| RunError::Data(format!("GNSS antenna lever arm: {e}")))?;
    let (ext, gap) = run.manifest.odometry.bounds_ns();
    let mut samples = Vec::new();
    for f in fixes.iter().filter(|f| f.status >= 0) {
        let Ok(imu_pose) = imu_t.at(f.header.stamp_ns, ext, gap) else {
            continue;
        };
        let rot = (imu_pose * vehicle_in_imu).rotation;
        let antenna = enu.to_enu(f.latitude, f.longitude, f.altitude);
        let position = antenna - rot * antenna_in_vehicle.translation.vector;
        samples.push((
            f.header.stamp_ns,
            Isometry3::from_parts(Translation3::from(position), rot),
        ));
    }
    Ok((
        Trajectory::new("gnss", "enu", &frames.vehicle, samples),
        enu,
    ))
}

fn file(run: &Run, cal: &Calibration, name: &str) -> Result<Trajectory, RunError> {
    let f = run
        .manifest
        .odometry
        .files
        .iter()
        .find(|f| f.name == name)
        .ok_or_else(|| data_err(run, format!("no odometry source `{name}`")))?;
    let base = run.manifest.base();
    let path = base.join(&f.path);
    let read = |p: &std::path::Path| {
        std::fs::read_to_string(p).map_err(|e| data_err(run, format!("{}: {e}", p.display())))
    };
    let vehicle = &run.manifest.odometry.frames.vehicle;
    let body = f.body.clone().unwrap_or_else(|| vehicle.clone());
    let t = match f.format {
        TrajectoryFormat::Tum => read_tum(
            &read(&path)?,
            &path.display().to_string(),
            name,
            name,
            &body,
        ),
        TrajectoryFormat::Kitti => {
            let times = base.join(f.times.as_deref().unwrap_or_default());
            read_kitti(
                &read(&path)?,
                &read(&times)?,
                f.start_ns.unwrap_or(0),
                &path.display().to_string(),
                name,
                name,
                &body,
            )
        }
    }
    .map_err(RunError::Data)?;
    Ok(t.rebody(vehicle, &vehicle_in(cal, vehicle, &body)?))
}

/// Loads a source as poses of the vehicle frame in the source's own world frame (anchor it
/// with [`Trajectory::anchored`] at the run's common start, see `assemble::anchor_ns`).
pub fn load_source(
    run: &Run,
    cal: &Calibration,
    source: &OdometrySource,
) -> Result<Trajectory, RunError> {
    let frames = &run.manifest.odometry.frames;
    let t = match source {
        OdometrySource::Fastlio2 => odometry_role(
            run,
            cal,
            SensorRole::Fastlio2,
            "fastlio2",
            &frames.fastlio2_body,
        )?,
        OdometrySource::Liosam => {
            odometry_role(run, cal, SensorRole::Liosam, "liosam", &frames.liosam_body)?
        }
        OdometrySource::Wheel => {
            odometry_role(run, cal, SensorRole::Wheel, "wheel", &frames.wheel_body)?
        }
        OdometrySource::Gnss => gnss(run, cal)?,
        OdometrySource::File(name) => file(run, cal, name)?,
    };
    if t.is_empty() {
        return Err(data_err(
            run,
            format!("odometry source {} has no poses", source.name()),
        ));
    }
    Ok(t)
}
