//! KITTI raw, as `pykitti.raw(base, date, drive)` and kitti2bag read it:
//! `<root>/<date>/calib_*.txt` and `<root>/<date>/<date>_drive_<NNNN>_sync/<stream>/`.

mod calib;
mod drive;
mod oxts;
mod streams;
mod timestamps;

use std::path::Path;

use crate::dates::{looks_like_date, parse_date};
use crate::problem::{Findings, ROOT_PATH};
use crate::report::Report;
use crate::tree::{join, Kind, Tree};
use crate::LAYOUT_KITTI_RAW;

const CHECK_LAYOUT: &str = "kitti-raw layout";
const DATE_SEPARATOR: u8 = b'_';
const DRIVE_INFIX: &str = "_drive_";
const DRIVE_SUFFIX: &str = "_sync";
const DRIVE_DIGITS: usize = 4;

/// Validates a KITTI raw layout. `root` is the folder holding `<date>/` (what pykitti.raw takes
/// as base_path).
pub fn validate_kitti_raw(root: &Path) -> Report {
    kitti_raw_in(&Tree::new(root))
}

/// [`validate_kitti_raw`] of a folder on disk or inside an archive.
pub(crate) fn kitti_raw_in(tree: &Tree) -> Report {
    let mut findings = Findings::default();
    check_root(tree, &mut findings);
    Report::from_findings(LAYOUT_KITTI_RAW, tree.shown_root(), findings)
}

fn check_root(tree: &Tree, findings: &mut Findings) {
    let entries = match tree.list("") {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                CHECK_LAYOUT,
                ROOT_PATH,
                None,
                "a readable folder holding <date>/ folders",
                e.to_string(),
            );
            return;
        }
    };
    let mut dates = 0;
    for entry in &entries {
        if entry.kind != Kind::Dir || !looks_like_date(&entry.name, DATE_SEPARATOR) {
            continue;
        }
        if let Err(why) = parse_date(&entry.name, DATE_SEPARATOR) {
            findings.add(
                CHECK_LAYOUT,
                &entry.name,
                None,
                "a date folder YYYY_MM_DD naming a real day",
                why,
            );
            continue;
        }
        dates += 1;
        check_date_folder(tree, &entry.name, findings);
    }
    if dates == 0 {
        findings.add(
            CHECK_LAYOUT,
            ROOT_PATH,
            None,
            "at least one <date>/ folder named YYYY_MM_DD",
            format!("none among {} entries", entries.len()),
        );
    }
}

fn is_drive_name(date: &str, name: &str) -> bool {
    name.strip_prefix(date)
        .and_then(|rest| rest.strip_prefix(DRIVE_INFIX))
        .and_then(|rest| rest.strip_suffix(DRIVE_SUFFIX))
        .is_some_and(|digits| {
            digits.len() == DRIVE_DIGITS && digits.bytes().all(|b| b.is_ascii_digit())
        })
}

fn check_date_folder(tree: &Tree, date: &str, findings: &mut Findings) {
    let entries = match tree.list(date) {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                CHECK_LAYOUT,
                date,
                None,
                "a readable date folder",
                e.to_string(),
            );
            return;
        }
    };
    let mut cameras = calib::CameraFacts::default();
    let mut drives = 0;
    for entry in entries.iter().filter(|e| e.name.contains(DRIVE_INFIX)) {
        let rel = join(date, &entry.name);
        if entry.kind == Kind::Dir && is_drive_name(date, &entry.name) {
            drives += 1;
            drive::check_drive(tree, &rel, &mut cameras, findings);
        } else {
            let what = if entry.kind == Kind::Dir {
                "a folder of another name"
            } else {
                "not a folder"
            };
            findings.add(
                CHECK_LAYOUT,
                &rel,
                None,
                format!("a drive folder named {date}_drive_NNNN_sync"),
                what,
            );
        }
    }
    if drives == 0 {
        findings.add(
            CHECK_LAYOUT,
            date,
            None,
            format!("at least one {date}_drive_NNNN_sync/ folder"),
            "none",
        );
    }
    calib::check_calib(tree, date, &cameras, findings);
}
