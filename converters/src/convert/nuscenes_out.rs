//! nuScenes: key frames about `keyframe_hz` on the LIDAR_TOP stream where every channel has a
//! sample within the tolerance and an ego pose; every other message of every channel a sweep
//! pointing at the following closest key frame of its scene.

use super::plan::{Context, FileKind, Output, Plan};
use super::{ConvertError, Target};
use crate::nuscenes::{
    map_png, token, CalibratedSensor, Channel, EgoPose, Log, Map, MapFrame, Sample, SampleData,
    Scene, Sensor, Tables, CHANNELS,
};
use crate::output::write_atomic;
use crate::sync::{collect_streams, synchronise, Sample as StreamSample, SyncOptions};
use irispath_ingest::role::SensorRole;
use nalgebra::Vector2;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The nuScenes tables and files of a run.
pub(crate) struct NuscenesPlan {
    pub tables: Tables,
    pub left_out: BTreeMap<String, usize>,
    pub map_png: Vec<u8>,
    pub map_filename: String,
    pub version_dir: PathBuf,
}

fn us(ns: i64) -> i64 {
    ns.div_euclid(1000)
}

fn wxyz(q: &nalgebra::UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Plans the nuScenes files and builds every table.
pub(crate) fn plan(ctx: &Context<'_>, plan: &mut Plan) -> Result<NuscenesPlan, ConvertError> {
    let run = ctx.run;
    let run_id = run.id().to_string();
    let channels: Vec<Channel> = CHANNELS
        .iter()
        .copied()
        .filter(|c| run.roles.contains_key(&c.role))
        .collect();
    let reference = channels
        .iter()
        .find(|c| c.name == "LIDAR_TOP")
        .or_else(|| channels.first())
        .copied()
        .ok_or_else(|| {
            ConvertError::Data("no nuScenes channel (camera or LiDAR) in the run".into())
        })?;
    let roles: Vec<SensorRole> = channels.iter().map(|c| c.role).collect();
    let streams = collect_streams(run, &roles, run.manifest.sync.stamp)?;
    let (ext, gap) = ctx.bounds();
    let pose_at = |t: i64| ctx.primary.at(t, ext, gap).ok();
    let partners: Vec<SensorRole> = roles
        .iter()
        .copied()
        .filter(|r| *r != reference.role)
        .collect();
    let synced = synchronise(
        &streams,
        &SyncOptions {
            reference: reference.role,
            partners,
            tolerance_ns: ctx.sync_tolerance_ns,
        },
    );
    let ref_period = synced
        .report
        .streams
        .iter()
        .find(|s| s.role == reference.role)
        .map(|s| (s.median_period_ms * 1e6) as i64)
        .unwrap_or(0);
    let period = (1e9 / ctx.opts.keyframe_hz.max(1e-3)) as i64;
    // Key frames: complete frames with an ego pose for every channel sample, about `period` apart.
    let mut keys: Vec<BTreeMap<SensorRole, StreamSample>> = Vec::new();
    let mut last: Option<i64> = None;
    for f in &synced.frames {
        if !f.complete() {
            continue;
        }
        let t = f.reference.stamp_ns;
        if last.is_some_and(|l| t < l + period - ref_period / 2) {
            continue;
        }
        let mut members: BTreeMap<SensorRole, StreamSample> = f
            .partners
            .iter()
            .filter_map(|(r, s)| s.map(|s| (*r, s)))
            .collect();
        members.insert(reference.role, f.reference);
        if members.values().all(|s| pose_at(s.stamp_ns).is_some()) {
            keys.push(members);
            last = Some(t);
        }
    }
    if keys.is_empty() {
        return Err(ConvertError::Data(
            "no key frame: no frame has every channel within the tolerance and an ego pose".into(),
        ));
    }
    // Scenes: consecutive key frames, split every `scene_seconds` when asked.
    let key_t: Vec<i64> = keys.iter().map(|k| k[&reference.role].stamp_ns).collect();
    let mut scene_of_key = Vec::with_capacity(keys.len());
    let mut scene = 0usize;
    let mut scene_start = key_t[0];
    for &t in &key_t {
        if let Some(s) = ctx.opts.scene_seconds {
            if (t - scene_start) as f64 * 1e-9 >= s {
                scene += 1;
                scene_start = t;
            }
        }
        scene_of_key.push(scene);
    }
    let n_scenes = scene + 1;
    let log_token = token(&["log", &run_id]);
    let sample_tokens: Vec<String> = key_t
        .iter()
        .map(|t| token(&["sample", &run_id, &t.to_string()]))
        .collect();
    let scene_tokens: Vec<String> = (0..n_scenes)
        .map(|i| token(&["scene", &run_id, &i.to_string()]))
        .collect();
    let mut tables = Tables::default();
    for (i, t) in key_t.iter().enumerate() {
        let same = |j: usize| scene_of_key[j] == scene_of_key[i];
        tables.sample.push(Sample {
            token: sample_tokens[i].clone(),
            timestamp: us(*t),
            prev: if i > 0 && same(i - 1) {
                sample_tokens[i - 1].clone()
            } else {
                String::new()
            },
            next: if i + 1 < key_t.len() && same(i + 1) {
                sample_tokens[i + 1].clone()
            } else {
                String::new()
            },
            scene_token: scene_tokens[scene_of_key[i]].clone(),
        });
    }
    for (s, scene_token) in scene_tokens.iter().enumerate().take(n_scenes) {
        let members: Vec<usize> = (0..keys.len()).filter(|&i| scene_of_key[i] == s).collect();
        let (first, last) = (members[0], members[members.len() - 1]);
        tables.scene.push(Scene {
            token: scene_token.clone(),
            log_token: log_token.clone(),
            nbr_samples: members.len(),
            first_sample_token: sample_tokens[first].clone(),
            last_sample_token: sample_tokens[last].clone(),
            name: if n_scenes == 1 {
                run_id.clone()
            } else {
                format!("{run_id}-{s:03}")
            },
            description: format!(
                "{}, {}, {}",
                run.manifest.metadata.lighting.name(),
                serde_json::to_value(run.manifest.metadata.weather)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default(),
                run.manifest.metadata.route_id
            ),
        });
    }
    // The global (map) frame: the world shifted so the map's lower-left corner is its origin.
    let path: Vec<Vector2<f64>> = ctx
        .primary
        .poses
        .iter()
        .map(|p| Vector2::new(p.translation.x, p.translation.y))
        .collect();
    let map_frame = MapFrame::around(&path);
    let vehicle = &run.manifest.odometry.frames.vehicle;
    let root = ctx.root(Target::Nuscenes);
    let mut left_out: BTreeMap<String, usize> = BTreeMap::new();
    for ch in &channels {
        let frame = ctx.frame(ch.role)?;
        let sensor_token = token(&["sensor", ch.name]);
        let cs_token = token(&["calibrated_sensor", &run_id, ch.name]);
        tables.sensor.push(Sensor {
            token: sensor_token.clone(),
            channel: ch.name.into(),
            modality: if ch.camera {
                "camera".into()
            } else {
                "lidar".into()
            },
        });
        let pose = ctx
            .cal
            .graph
            .pose(frame, vehicle)
            .map_err(|e| ConvertError::Data(format!("{}: {e}", ch.name)))?;
        let t = pose.translation.vector;
        let (width, height, intrinsic) = match ctx.cal.cameras.get(frame) {
            Some(c) if ch.camera => {
                let k = c.k();
                (
                    c.width,
                    c.height,
                    (0..3).map(|r| [k[(r, 0)], k[(r, 1)], k[(r, 2)]]).collect(),
                )
            }
            None if ch.camera => {
                return Err(ConvertError::Data(format!(
                    "{}: no camera model for frame {frame}",
                    ch.name
                )))
            }
            _ => (0, 0, Vec::new()),
        };
        tables.calibrated_sensor.push(CalibratedSensor {
            token: cs_token.clone(),
            sensor_token,
            translation: [t.x, t.y, t.z],
            rotation: wxyz(&pose.rotation),
            camera_intrinsic: intrinsic,
        });
        let (ext_name, format, kind) = match (ch.camera, ch.role) {
            (true, SensorRole::Ir) => ("png", "png", FileKind::Png),
            (true, _) => ("jpg", "jpg", FileKind::Jpeg),
            (false, _) => ("pcd.bin", "pcd", FileKind::PcdBin),
        };
        let key_ordinals: BTreeMap<usize, usize> = keys
            .iter()
            .enumerate()
            .map(|(i, k)| (k[&ch.role].ordinal, i))
            .collect();
        let mut records: Vec<SampleData> = Vec::new();
        let samples = &streams[&ch.role].samples;
        for s in samples {
            let Some(ego) = pose_at(s.stamp_ns) else {
                *left_out
                    .entry(format!("{}: no ego pose", ch.name))
                    .or_default() += 1;
                continue;
            };
            let (sample_index, key) = match key_ordinals.get(&s.ordinal) {
                Some(&i) => (i, true),
                None => match key_t.partition_point(|&k| us(k) < us(s.stamp_ns)) {
                    i if i < key_t.len() => (i, false),
                    _ => {
                        *left_out
                            .entry(format!("{}: after the last key frame", ch.name))
                            .or_default() += 1;
                        continue;
                    }
                },
            };
            let stamp = s.stamp_ns.to_string();
            let filename = format!(
                "{}/{}/{}__{}__{}.{}",
                if key { "samples" } else { "sweeps" },
                ch.name,
                run_id,
                ch.name,
                us(s.stamp_ns),
                ext_name
            );
            let ego_token = token(&["ego_pose", &run_id, ch.name, &stamp]);
            let g = ego.translation.vector;
            tables.ego_pose.push(EgoPose {
                token: ego_token.clone(),
                timestamp: us(s.stamp_ns),
                rotation: wxyz(&ego.rotation),
                translation: [g.x + map_frame.offset.x, g.y + map_frame.offset.y, g.z],
            });
            plan.add(
                ch.role,
                s.ordinal,
                Output {
                    target: Target::Nuscenes,
                    kind,
                    path: root.join(&filename),
                },
            );
            records.push(SampleData {
                token: token(&["sample_data", &run_id, ch.name, &stamp]),
                sample_token: sample_tokens[sample_index].clone(),
                ego_pose_token: ego_token,
                calibrated_sensor_token: cs_token.clone(),
                timestamp: us(s.stamp_ns),
                fileformat: format.into(),
                is_key_frame: key,
                height,
                width,
                filename,
                prev: String::new(),
                next: String::new(),
            });
        }
        // prev/next along the channel within each scene.
        let scene_of = |r: &SampleData| {
            sample_tokens
                .iter()
                .position(|t| *t == r.sample_token)
                .map(|i| scene_of_key[i])
        };
        for i in 0..records.len() {
            if i > 0 && scene_of(&records[i - 1]) == scene_of(&records[i]) {
                records[i].prev = records[i - 1].token.clone();
                let tok = records[i].token.clone();
                records[i - 1].next = tok;
            }
        }
        tables.sample_data.extend(records);
    }
    let map_token = token(&["map", &run_id]);
    let map_filename = format!("maps/{map_token}.png");
    let meta = &run.manifest.metadata;
    tables.log.push(Log {
        token: log_token.clone(),
        logfile: run_id.clone(),
        vehicle: meta.vehicle.clone(),
        date_captured: meta.start_local.format("%Y-%m-%d").to_string(),
        location: meta.location.clone(),
    });
    tables.map.push(Map {
        token: map_token,
        log_tokens: vec![log_token.clone()],
        category: "semantic_prior".into(),
        filename: map_filename.clone(),
    });
    let mut m = serde_json::json!({"token": log_token, "run_id": run_id});
    if let (Some(obj), Some(md)) = (m.as_object_mut(), meta.to_json().as_object()) {
        for (k, v) in md {
            obj.insert(k.clone(), v.clone());
        }
    }
    tables.log_metadata.push(m);
    let map_png = map_png(&map_frame, &path).map_err(ConvertError::Data)?;
    let version_dir = root.join(&ctx.opts.nuscenes_version);
    Ok(NuscenesPlan {
        tables,
        left_out,
        map_png,
        map_filename,
        version_dir,
    })
}

/// Writes the tables and the map.
pub(crate) fn finish(ctx: &Context<'_>, n: &NuscenesPlan) -> Result<(), ConvertError> {
    let root = ctx.root(Target::Nuscenes);
    write_atomic(&root.join(&n.map_filename), &n.map_png)?;
    for (name, text) in n
        .tables
        .files()
        .map_err(|e| ConvertError::Data(format!("nuScenes tables: {e}")))?
    {
        write_atomic(&n.version_dir.join(name), text.as_bytes())?;
    }
    Ok(())
}
