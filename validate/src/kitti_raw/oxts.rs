//! oxts: `dataformat.txt` and one line of 30 values per `data/NNNNNNNNNN.txt`.

use crate::frames::FrameFiles;
use crate::problem::{rec, Findings};
use crate::text::{parse_finite, quote, read_checked};
use crate::tree::{join, Tree};

const CHECK: &str = "kitti-raw oxts";
const DATAFORMAT: &str = "dataformat.txt";
const MAX_OXTS_BYTES: u64 = 64 * 1024;

/// The 30 values of an oxts line, in order.
const FIELDS: [&str; 30] = [
    "lat", "lon", "alt", "roll", "pitch", "yaw", "vn", "ve", "vf", "vl", "vu", "ax", "ay", "az",
    "af", "al", "au", "wx", "wy", "wz", "wf", "wl", "wu", "posacc", "velacc", "navstat", "numsats",
    "posmode", "velmode", "orimode",
];
/// The first 25 are floats, the last 5 integers.
const FLOAT_FIELDS: usize = 25;
const LAT_LIMIT: f64 = 90.0;
const LON_LIMIT: f64 = 180.0;

/// `dataformat.txt` must be there and not empty.
pub(crate) fn check_dataformat(tree: &Tree, dir: &str, findings: &mut Findings) {
    let rel = join(dir, DATAFORMAT);
    match tree.size(&rel) {
        Ok(0) => findings.add(
            CHECK,
            &rel,
            None,
            "a description of the 30 oxts values",
            "an empty file",
        ),
        Ok(_) => findings.files_checked += 1,
        Err(e) => findings.add(
            CHECK,
            &rel,
            None,
            "a description of the 30 oxts values",
            e.to_string(),
        ),
    }
}

/// Checks every oxts frame file (in parallel), reporting in frame order.
pub(crate) fn check_oxts_frames(
    tree: &Tree,
    dir: &str,
    files: &FrameFiles,
    findings: &mut Findings,
) {
    findings.check_each(&files.entries(), |(_, name), part| {
        check_oxts_file(tree, &join(dir, name), part);
    });
}

fn check_oxts_file(tree: &Tree, rel: &str, findings: &mut Findings) {
    let Some(text) = read_checked(tree, rel, MAX_OXTS_BYTES, CHECK, "one oxts line", findings)
    else {
        return;
    };
    findings.records_checked += 1;
    let body = text.strip_suffix('\n').unwrap_or(&text);
    if body.contains('\n') {
        let lines = body.split('\n').count();
        findings.add(
            CHECK,
            rel,
            None,
            "exactly one line",
            format!("{lines} lines"),
        );
        return;
    }
    let values: Vec<&str> = body.split_ascii_whitespace().collect();
    if values.len() != FIELDS.len() {
        findings.add(
            CHECK,
            rel,
            rec("line 1"),
            format!("{} space-separated values", FIELDS.len()),
            format!("{}", values.len()),
        );
        return;
    }
    for (i, (value, field)) in values.iter().zip(FIELDS).enumerate() {
        let record = rec(format!("value {} ({field})", i + 1));
        if i < FLOAT_FIELDS {
            match parse_finite(value) {
                Ok(v) => {
                    let limit = match field {
                        "lat" => Some(LAT_LIMIT),
                        "lon" => Some(LON_LIMIT),
                        _ => None,
                    };
                    if let Some(limit) = limit.filter(|limit| v.abs() > *limit) {
                        findings.add(
                            CHECK,
                            rel,
                            record,
                            format!("{field} in [-{limit}, {limit}] degrees"),
                            value.to_string(),
                        );
                    }
                }
                Err(why) => findings.add(CHECK, rel, record, "a finite float", why),
            }
        } else if value.parse::<i64>().is_err() {
            findings.add(CHECK, rel, record, "an integer", quote(value));
        }
    }
}
