//! A folder of PNG frames: every frame decodable, one pixel format, one size.

use image::{ColorType, ImageFormat};
use rayon::prelude::*;

use crate::frames::FrameFiles;
use crate::images::{describe_color, ImageError, ImageInfo};
use crate::problem::Findings;
use crate::tree::{join, Tree};

const CHECK_DECODE: &str = "image decodable";
const CHECK_PIXELS: &str = "image pixel format";
const CHECK_SIZE: &str = "image size";

/// Which pixel formats a camera folder may hold.
#[derive(Clone, Copy, Debug)]
pub(crate) enum PixelRule {
    /// Exactly this one, for the reason given.
    Exactly(ColorType, &'static str),
    /// 8- or 16-bit grayscale, the same in every frame.
    Gray,
}

impl PixelRule {
    fn accepts(&self, color: ColorType) -> bool {
        match self {
            PixelRule::Exactly(wanted, _) => *wanted == color,
            PixelRule::Gray => matches!(color, ColorType::L8 | ColorType::L16),
        }
    }

    fn describe(&self) -> String {
        match self {
            PixelRule::Exactly(wanted, why) => format!("{} ({why})", describe_color(*wanted)),
            PixelRule::Gray => "8- or 16-bit grayscale".to_string(),
        }
    }
}

/// Decodes every frame of `dir` (in parallel) and reports, in frame order, frames that do not
/// decode, do not follow `rule`, or differ in size or pixel format from the first frame.
/// Returns the size of the first decodable frame.
pub(crate) fn check_png_frames(
    tree: &Tree,
    dir: &str,
    files: &FrameFiles,
    rule: PixelRule,
    findings: &mut Findings,
) -> Option<(u32, u32)> {
    let decoded: Vec<(String, Result<ImageInfo, ImageError>)> = files
        .entries()
        .par_iter()
        .map(|(_, name)| {
            let rel = join(dir, name);
            let info = tree.decode_image(&rel, ImageFormat::Png);
            (rel, info)
        })
        .collect();
    let mut first: Option<(String, ImageInfo)> = None;
    for (rel, result) in decoded {
        findings.files_checked += 1;
        findings.records_checked += 1;
        let info = match result {
            Ok(info) => info,
            Err(e) => {
                findings.add(CHECK_DECODE, &rel, None, "a decodable PNG", e.to_string());
                continue;
            }
        };
        if !rule.accepts(info.color) {
            findings.add(
                CHECK_PIXELS,
                &rel,
                None,
                rule.describe(),
                describe_color(info.color),
            );
        }
        match &first {
            None => first = Some((rel, info)),
            Some((first_rel, first_info)) => {
                if (info.width, info.height) != (first_info.width, first_info.height) {
                    findings.add(
                        CHECK_SIZE,
                        &rel,
                        None,
                        format!(
                            "{}x{} like {first_rel}",
                            first_info.width, first_info.height
                        ),
                        format!("{}x{}", info.width, info.height),
                    );
                }
                if info.color != first_info.color && rule.accepts(info.color) {
                    findings.add(
                        CHECK_PIXELS,
                        &rel,
                        None,
                        format!("{} like {first_rel}", describe_color(first_info.color)),
                        describe_color(info.color),
                    );
                }
            }
        }
    }
    first.map(|(_, info)| (info.width, info.height))
}
