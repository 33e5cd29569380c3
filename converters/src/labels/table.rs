//! labels.parquet: one row per (window, camera); the PSD options and the run metadata as the
//! file's key-value metadata. Columns documented in schemas/labels.schema.json.

use super::psd::{Detrend, Integration};
use super::{LabelOptions, LabelRow};
use crate::run::Run;
use crate::table::{run_metadata_pairs, write_parquet, TableError};
use arrow_array::{ArrayRef, Float64Array, Int32Array, Int64Array, StringArray};
use arrow_schema::{DataType, Field};
use std::path::Path;
use std::sync::Arc;

/// Column names, in order.
pub const LABEL_COLUMNS: [&str; 19] = [
    "run_id",
    "stamp_ns",
    "window_start_ns",
    "window_end_ns",
    "imu_rate_hz",
    "psd_area",
    "speed_mps",
    "vx_mps",
    "vy_mps",
    "cost",
    "camera",
    "image_stamp_ns",
    "image_path",
    "patch_u",
    "patch_v",
    "patch_size",
    "footprint_x",
    "footprint_y",
    "lighting",
];

fn detrend_name(d: Detrend) -> &'static str {
    match d {
        Detrend::Constant => "constant",
        Detrend::Linear => "linear",
        Detrend::None => "none",
    }
}

fn integration_name(i: Integration) -> &'static str {
    match i {
        Integration::Trapezoid => "trapezoid",
        Integration::Rectangle => "rectangle",
    }
}

/// Writes the rows.
pub(crate) fn write(
    path: &Path,
    run: &Run,
    rows: &[LabelRow],
    o: &LabelOptions,
) -> Result<(), TableError> {
    let lighting = run.manifest.metadata.lighting.name();
    let f64s = |f: &dyn Fn(&LabelRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let i64s = |f: &dyn Fn(&LabelRow) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from(vec![run.id(); rows.len()])),
        i64s(&|r| r.window.stamp_ns),
        i64s(&|r| r.window.window_start_ns),
        i64s(&|r| r.window.window_end_ns),
        f64s(&|r| r.window.imu_rate_hz),
        f64s(&|r| r.window.psd_area),
        f64s(&|r| r.window.speed_mps),
        f64s(&|r| r.window.vx_mps),
        f64s(&|r| r.window.vy_mps),
        f64s(&|r| r.window.cost),
        Arc::new(StringArray::from(
            rows.iter().map(|r| r.camera.name()).collect::<Vec<_>>(),
        )),
        Arc::new(Int64Array::from(
            rows.iter()
                .map(|r| r.sighting.as_ref().map(|s| s.image_stamp_ns))
                .collect::<Vec<_>>(),
        )),
        Arc::new(StringArray::from(
            rows.iter()
                .map(|r| r.sighting.as_ref().map(|s| s.image_path.as_str()))
                .collect::<Vec<_>>(),
        )),
        Arc::new(Float64Array::from(
            rows.iter()
                .map(|r| r.sighting.as_ref().map(|s| s.patch_u))
                .collect::<Vec<_>>(),
        )),
        Arc::new(Float64Array::from(
            rows.iter()
                .map(|r| r.sighting.as_ref().map(|s| s.patch_v))
                .collect::<Vec<_>>(),
        )),
        Arc::new(Int32Array::from(
            rows.iter()
                .map(|r| r.sighting.as_ref().map(|s| s.patch_size))
                .collect::<Vec<_>>(),
        )),
        f64s(&|r| r.footprint.x),
        f64s(&|r| r.footprint.y),
        Arc::new(StringArray::from(vec![lighting; rows.len()])),
    ];
    let nullable = [
        "image_stamp_ns",
        "image_path",
        "patch_u",
        "patch_v",
        "patch_size",
    ];
    let types = [
        DataType::Utf8,
        DataType::Int64,
        DataType::Int64,
        DataType::Int64,
        DataType::Float64,
        DataType::Float64,
        DataType::Float64,
        DataType::Float64,
        DataType::Float64,
        DataType::Float64,
        DataType::Utf8,
        DataType::Int64,
        DataType::Utf8,
        DataType::Float64,
        DataType::Float64,
        DataType::Int32,
        DataType::Float64,
        DataType::Float64,
        DataType::Utf8,
    ];
    let fields = LABEL_COLUMNS
        .iter()
        .zip(types)
        .map(|(n, t)| Field::new(*n, t, nullable.contains(n)))
        .collect();
    let mut meta = vec![
        ("psd_method".to_string(), "welch".to_string()),
        ("psd_nperseg".into(), o.nperseg.to_string()),
        ("psd_noverlap".into(), o.noverlap.to_string()),
        ("psd_window".into(), o.window.name().to_string()),
        ("psd_detrend".into(), detrend_name(o.detrend).into()),
        ("psd_band_lo_hz".into(), o.band_lo_hz.to_string()),
        ("psd_band_hi_hz".into(), o.band_hi_hz.to_string()),
        (
            "psd_integration".into(),
            integration_name(o.integration).into(),
        ),
        ("psd_scaling".into(), "density".into()),
        ("window_s".into(), o.window_s.to_string()),
        ("hop_s".into(), o.hop_s.to_string()),
        ("cost_offset".into(), o.cost_offset.to_string()),
        (
            "cost_formula".into(),
            "psd_area / (speed_mps + cost_offset), speed_mps = hypot(vx_mps, vy_mps)".into(),
        ),
        (
            "acceleration".into(),
            "IMU specific force rotated to the gravity-aligned world z by the IMU orientation"
                .into(),
        ),
        ("footprint_m".into(), o.footprint_m.to_string()),
        (
            "ir_frames".into(),
            if o.paired_ir {
                "IR frames with an RGB partner within the sync tolerance (those irispath pairs writes)"
            } else {
                "every IR frame"
            }
            .into(),
        ),
        ("ground_z_m".into(), o.ground_z_m.to_string()),
        (
            "primary_odometry".into(),
            run.manifest.odometry.primary.clone(),
        ),
    ];
    meta.extend(run_metadata_pairs(
        run.id(),
        &run.manifest.metadata.to_json(),
    ));
    write_parquet(path, fields, columns, &meta)
}
