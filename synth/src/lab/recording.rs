//! A lab run written as a recording (RGB, IR, their camera_info, Mid360, /tf_static), with
//! its truth and run manifest beside it.

use super::imaging::{ir_frame, render_clean, rgb_frame, LabCamera};
use super::layout::LabLayout;
use super::scan::lab_scan;
use super::truth::{rows, LabFrames, LabTruth};
use super::{LabConfig, LabRig, LAB_CAMERA_HZ};
use crate::data::TransformData;
use crate::noise::hash3;
use crate::recording::messages;
use crate::recording::{manifest_path, truth_path, RecordingError, WrittenRun};
use crate::rig::Frame;
use crate::schedule::SensorId;
use crate::time;
use irispath_ingest::msgdef::TypeName;
use irispath_ingest::writer::{OutputFormat, RecordingWriter, Topic};
use rayon::prelude::*;
use std::path::Path;

/// Delay of the thermal frames after the RGB frames, nanoseconds.
const IR_DELAY_NS: u64 = 13_000_000;
/// Delay between a sample's stamp and its log time, nanoseconds.
const LOG_DELAY_NS: u64 = 4_000_000;
/// Pseudo sequence number of the thermal fixed pattern's seed.
const IR_FPN_SEQ: u64 = u64::MAX;

/// What one message of the lab run is.
#[derive(Clone, Copy, Debug)]
enum Sample {
    TfStatic,
    Camera(LabCamera, u32),
    Info(LabCamera, u32),
    Scan(u32),
}

fn atomic_write(path: &Path, text: &[u8]) -> Result<(), RecordingError> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, text).map_err(|e| RecordingError::Io {
        path: tmp.clone(),
        source: e,
    })?;
    std::fs::rename(&tmp, path).map_err(|e| RecordingError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

fn manifest_text(cfg: &LabConfig, recording_name: &str) -> String {
    format!(
        "# A synthetic lab run written by `irispath synth --scene lab` (seed {seed}): the rig \
         stands still;\n# /tf_static holds camera extrinsics perturbed by {deg} deg and {cm} cm, \
         the truth is in the .truth.json beside it.\n\
         [run]\n\
         id = \"synth-lab-{seed}\"\n\
         recordings = [\"{recording_name}\"]\n\
         \n\
         [metadata]\n\
         start_local = {start}\n\
         driver_id = \"D00\"\n\
         route_id = \"LAB\"\n\
         temperature_c = 22.0\n\
         weather = \"clear\"\n\
         lighting = \"day\"\n\
         notes = \"synthetic lab calibration run, {seconds} s\"\n",
        seed = cfg.seed,
        deg = cfg.perturb_deg,
        cm = cfg.perturb_cm,
        start = time::start_iso_ist(false),
        seconds = cfg.seconds,
    )
}

/// Writes the lab run of `cfg` to `out`, its truth and manifest beside it; `progress(done,
/// total)` after each message.
pub fn write_lab_recording(
    cfg: &LabConfig,
    out: &Path,
    format: OutputFormat,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<WrittenRun, RecordingError> {
    cfg.validate()
        .map_err(|e| RecordingError::Truth(e.to_string()))?;
    let layout = LabLayout::new(cfg.seed);
    let lab = LabRig::new(cfg);
    let rig = &lab.rig;
    let start = time::start_unix_ns(false);
    let duration = (cfg.seconds * 1e9).round() as u64;
    let camera_step = (1e9 / LAB_CAMERA_HZ).round() as u64;
    let scan_step = (1e9 / rig.mid360_spec.rate_hz).round() as u64;
    let mut schedule: Vec<(u64, Sample)> = vec![(start, Sample::TfStatic)];
    for k in 0..duration.div_ceil(camera_step) {
        let t = start + k * camera_step;
        let k = k as u32;
        schedule.push((t, Sample::Camera(LabCamera::Rgb, k)));
        schedule.push((t, Sample::Info(LabCamera::Rgb, k)));
        if t + IR_DELAY_NS < start + duration {
            schedule.push((t + IR_DELAY_NS, Sample::Camera(LabCamera::Ir, k)));
            schedule.push((t + IR_DELAY_NS, Sample::Info(LabCamera::Ir, k)));
        }
    }
    for k in 0..duration.div_ceil(scan_step) {
        schedule.push((start + k * scan_step, Sample::Scan(k as u32)));
    }
    schedule.sort_by_key(|(t, s)| {
        let order = match s {
            Sample::TfStatic => 0,
            Sample::Info(..) => 1,
            Sample::Camera(..) => 2,
            Sample::Scan(_) => 3,
        };
        (*t, order)
    });

    let clean_rgb = render_clean(
        &layout,
        &rig.rgb_camera,
        &rig.rgb_camera_optical,
        LabCamera::Rgb,
    );
    let clean_ir = render_clean(
        &layout,
        &rig.ir_camera,
        &rig.ir_camera_optical,
        LabCamera::Ir,
    );

    let mut writer = RecordingWriter::create(out, format)?;
    let mut add = |sensor: SensorId, ty: &str, latched: bool| -> Result<Topic, RecordingError> {
        let name =
            TypeName::parse(ty).ok_or_else(|| RecordingError::Truth(format!("bad type {ty}")))?;
        Ok(writer.add_topic(sensor.topic(), &name, latched)?)
    };
    let tf_topic = add(SensorId::TfStatic, "tf2_msgs/msg/TFMessage", true)?;
    let rgb_topic = add(SensorId::Rgb, "sensor_msgs/msg/Image", false)?;
    let rgb_info_topic = add(SensorId::RgbInfo, "sensor_msgs/msg/CameraInfo", false)?;
    let ir_topic = add(SensorId::Ir, "sensor_msgs/msg/Image", false)?;
    let ir_info_topic = add(SensorId::IrInfo, "sensor_msgs/msg/CameraInfo", false)?;
    let scan_topic = add(SensorId::Mid360, "livox_ros_driver2/msg/CustomMsg", false)?;
    let d = format.dialect();
    let transforms: Vec<TransformData> = Frame::ALL[1..]
        .iter()
        .map(|&f| TransformData {
            parent: Frame::BaseLink.name().to_owned(),
            child: f.name().to_owned(),
            transform: match f {
                Frame::RgbCameraOptical => lab.rgb_guess,
                Frame::IrCameraOptical => lab.ir_guess,
                other => rig.extrinsic(other),
            },
        })
        .collect();
    let fpn_seed = hash3(cfg.seed, 0x1a6_0002, IR_FPN_SEQ);
    let encode = |t: u64, s: Sample| -> Result<(&Topic, Vec<u8>), RecordingError> {
        let seed = |salt: u64, k: u32| hash3(cfg.seed, salt, u64::from(k));
        Ok(match s {
            Sample::TfStatic => (
                &tf_topic,
                tf_topic.serialise(&messages::tf_message(d, t, &transforms))?,
            ),
            Sample::Camera(LabCamera::Rgb, k) => {
                let img = rgb_frame(&clean_rgb, &rig.rgb_camera, seed(0x1a6_0010, k));
                (
                    &rgb_topic,
                    rgb_topic.serialise(&messages::image(d, k, t, &img))?,
                )
            }
            Sample::Camera(LabCamera::Ir, k) => {
                let img = ir_frame(&clean_ir, &rig.ir_camera, fpn_seed, seed(0x1a6_0011, k));
                (
                    &ir_topic,
                    ir_topic.serialise(&messages::image(d, k, t, &img))?,
                )
            }
            Sample::Info(LabCamera::Rgb, k) => (
                &rgb_info_topic,
                rgb_info_topic.serialise(&messages::camera_info(
                    d,
                    k,
                    t,
                    &rig.rgb_camera.camera_info(),
                ))?,
            ),
            Sample::Info(LabCamera::Ir, k) => (
                &ir_info_topic,
                ir_info_topic.serialise(&messages::camera_info(
                    d,
                    k,
                    t,
                    &rig.ir_camera.camera_info(),
                ))?,
            ),
            Sample::Scan(k) => {
                let scan = lab_scan(
                    &layout,
                    &rig.mid360_spec,
                    &rig.livox_mid360,
                    t,
                    time::seconds_between(start, t),
                    seed(0x1a6_0012, k),
                );
                (
                    &scan_topic,
                    scan_topic.serialise(&messages::livox_custom(d, k, t, &scan))?,
                )
            }
        })
    };
    let mut bytes = 0u64;
    let total = schedule.len();
    for (i, batch) in schedule.chunks(8).enumerate() {
        let encoded: Vec<Result<(&Topic, Vec<u8>), RecordingError>> =
            batch.par_iter().map(|&(t, s)| encode(t, s)).collect();
        for ((t, _), e) in batch.iter().zip(encoded) {
            let (topic, data) = e?;
            bytes += data.len() as u64;
            writer.write_raw(topic, t + LOG_DELAY_NS, &data)?;
        }
        progress(((i + 1) * 8).min(total), total);
    }
    let recording = writer.finish()?;

    let truth = LabTruth {
        scene: "lab".to_owned(),
        seed: cfg.seed,
        rgb_size: (rig.rgb_camera.width, rig.rgb_camera.height),
        ir_size: (rig.ir_camera.width, rig.ir_camera.height),
        perturb_deg: cfg.perturb_deg,
        perturb_cm: cfg.perturb_cm,
        frames: LabFrames {
            base: Frame::BaseLink.name().to_owned(),
            rgb: Frame::RgbCameraOptical.name().to_owned(),
            ir: Frame::IrCameraOptical.name().to_owned(),
            mid360: Frame::LivoxMid360.name().to_owned(),
        },
        rgb_from_mid360: rows(&lab.camera_from_mid360(&rig.rgb_camera_optical)),
        ir_from_mid360: rows(&lab.camera_from_mid360(&rig.ir_camera_optical)),
        rgb_from_ir: rows(&(rig.rgb_camera_optical.inverse() * rig.ir_camera_optical)),
        guess_rgb_from_mid360: rows(&lab.camera_from_mid360(&lab.rgb_guess)),
        guess_ir_from_mid360: rows(&lab.camera_from_mid360(&lab.ir_guess)),
        still_ns: (start, start + duration),
        layout: layout.records(),
    };
    let truth_file = truth_path(out);
    let text =
        serde_json::to_vec_pretty(&truth).map_err(|e| RecordingError::Truth(e.to_string()))?;
    atomic_write(&truth_file, &text)?;
    let manifest = manifest_path(&recording);
    let name = recording
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("run");
    atomic_write(&manifest, manifest_text(cfg, name).as_bytes())?;
    Ok(WrittenRun {
        recording,
        truth: truth_file,
        messages: total,
        bytes,
        manifest,
    })
}
