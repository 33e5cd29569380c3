//! pairs.parquet: one row a pair (columns in schemas/pairs.schema.json), the run metadata and
//! the warp parameters as key-value metadata.

use super::{PairRow, PairsOptions, WarpModel};
use crate::run::Run;
use crate::table::{run_metadata_pairs, write_parquet, TableError};
use arrow_array::builder::{Float64Builder, ListBuilder};
use arrow_array::{ArrayRef, Float64Array, Int64Array, StringArray};
use arrow_schema::{DataType, Field};
use std::path::Path;
use std::sync::Arc;

/// Column names, in order.
pub const PAIR_COLUMNS: [&str; 11] = [
    "run_id",
    "ir_stamp_ns",
    "rgb_stamp_ns",
    "dt_ns",
    "ir_path",
    "ir8_path",
    "rgb_path",
    "warp",
    "warp_model",
    "lighting",
    "speed_mps",
];

pub(crate) fn write(
    path: &Path,
    run: &Run,
    rows: &[PairRow],
    o: &PairsOptions,
) -> Result<(), TableError> {
    let strings = |f: &dyn Fn(&PairRow) -> String| -> ArrayRef {
        Arc::new(StringArray::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let ints = |f: &dyn Fn(&PairRow) -> i64| -> ArrayRef {
        Arc::new(Int64Array::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    // A list of 9 (not a fixed-size list: pyarrow 25 misreads null fixed-size lists that
    // arrow-rs writes) or null.
    let item = Arc::new(Field::new("item", DataType::Float64, false));
    let mut warp = ListBuilder::new(Float64Builder::new()).with_field(item.clone());
    for r in rows {
        match &r.warp {
            Some(h) => {
                for v in h {
                    warp.values().append_value(*v);
                }
                warp.append(true);
            }
            None => warp.append(false),
        }
    }
    let warp_field = Field::new("warp", DataType::List(item), true);
    let columns: Vec<ArrayRef> = vec![
        strings(&|_| run.id().to_string()),
        ints(&|r| r.ir_stamp_ns),
        ints(&|r| r.rgb_stamp_ns),
        ints(&|r| r.rgb_stamp_ns - r.ir_stamp_ns),
        strings(&|r| r.ir_path.clone()),
        strings(&|r| r.ir8_path.clone()),
        strings(&|r| r.rgb_path.clone()),
        Arc::new(warp.finish()),
        strings(&|_| o.warp.name().to_string()),
        strings(&|_| run.manifest.metadata.lighting.name().to_string()),
        Arc::new(Float64Array::from(
            rows.iter().map(|r| r.speed_mps).collect::<Vec<_>>(),
        )),
    ];
    let mut fields: Vec<Field> = PAIR_COLUMNS
        .iter()
        .map(|n| {
            Field::new(
                *n,
                if n.ends_with("_ns") {
                    DataType::Int64
                } else {
                    DataType::Utf8
                },
                false,
            )
        })
        .collect();
    fields[7] = warp_field;
    fields[10] = Field::new("speed_mps", DataType::Float64, true);
    let mut meta = vec![
        ("warp_model".to_string(), o.warp.name().to_string()),
        ("warp_definition".into(), "x_rgb ~ H x_ir between undistorted pixel coordinates (pixel centres at integers), H row-major, H[2][2] = 1".into()),
        ("rgb_format".into(), "RGBA PNG in the IR pixel grid; alpha 0 where no RGB pixel maps".into()),
        ("ir8_normalisation".into(), format!("counts clipped to the image's p{} and p{} (nearest rank), mapped linearly to 0..255", o.ir8_low_percentile, o.ir8_high_percentile)),
        ("ir8_low_percentile".into(), o.ir8_low_percentile.to_string()),
        ("ir8_high_percentile".into(), o.ir8_high_percentile.to_string()),
        ("speed_definition".into(), "hypot(vx, vy) of the primary odometry's vehicle-frame velocity at ir_stamp_ns (central difference over +-50 ms), as labels.parquet's speed_mps; null where the odometry has no pose".into()),
        ("primary_odometry".into(), run.manifest.odometry.primary.clone()),
    ];
    match o.warp {
        WarpModel::Ground { z_m } => meta.push(("ground_z_m".into(), z_m.to_string())),
        WarpModel::Depth { depth_m } => meta.push(("depth_m".into(), depth_m.to_string())),
        WarpModel::Lidar { max_hole_px } => {
            meta.push(("lidar_max_hole_px".into(), max_hole_px.to_string()))
        }
    }
    meta.extend(run_metadata_pairs(
        run.id(),
        &run.manifest.metadata.to_json(),
    ));
    write_parquet(path, fields, columns, &meta)
}
