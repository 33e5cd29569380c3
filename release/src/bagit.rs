//! BagIt 1.0 (RFC 8493): `bagit.txt`, `bag-info.txt`, `manifest-sha256.txt` and
//! `manifest-sha512.txt` over every payload file (sorted by the bytes of their paths, LF line
//! ends), and `tagmanifest-sha256.txt` over every other tag file.

use crate::error::ReleaseError;
use crate::hash::{digest_bytes, digest_file, Digests};
use crate::payload::PayloadFile;
use crate::progress::BuildProgress;
use rayon::prelude::*;
use std::path::Path;

/// `bagit.txt`.
pub const BAGIT_TXT: &str = "BagIt-Version: 1.0\nTag-File-Character-Encoding: UTF-8\n";

/// A payload file with its checksums.
#[derive(Clone, Debug)]
pub struct Hashed {
    /// Path in the bag (`data/...`).
    pub name: String,
    pub digests: Digests,
}

/// Hashes every payload file (SHA-256 and SHA-512 in one read), in parallel; sorted by name.
pub fn hash_payload(
    files: &[PayloadFile],
    progress: &dyn BuildProgress,
) -> Result<Vec<Hashed>, ReleaseError> {
    let mut out: Vec<Hashed> = files
        .par_iter()
        .map(|f| {
            let digests = digest_file(&f.path, true)?;
            progress.advance(1);
            Ok(Hashed {
                name: f.name.clone(),
                digests,
            })
        })
        .collect::<Result<_, ReleaseError>>()?;
    out.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(out)
}

/// The fields of `bag-info.txt`.
#[derive(Clone, Debug)]
pub struct BagInfo {
    pub source_organization: Option<String>,
    pub external_description: String,
    /// YYYY-MM-DD.
    pub bagging_date: String,
    pub external_identifier: String,
    pub software_agent: String,
    /// Bag-Group-Identifier and Bag-Count (K, N) of a split release.
    pub group: Option<(String, usize, usize)>,
}

/// One line value: line breaks and runs of whitespace become single spaces.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The text of `bag-info.txt` for a payload of `octets` bytes in `files` files.
pub fn bag_info_txt(info: &BagInfo, octets: u64, files: usize) -> String {
    let mut lines: Vec<(String, String)> = Vec::new();
    if let Some(org) = &info.source_organization {
        lines.push(("Source-Organization".into(), one_line(org)));
    }
    lines.push((
        "External-Description".into(),
        one_line(&info.external_description),
    ));
    lines.push(("Bagging-Date".into(), info.bagging_date.clone()));
    lines.push((
        "External-Identifier".into(),
        info.external_identifier.clone(),
    ));
    lines.push(("Payload-Oxum".into(), format!("{octets}.{files}")));
    lines.push(("Bag-Software-Agent".into(), one_line(&info.software_agent)));
    if let Some((group, k, n)) = &info.group {
        lines.push(("Bag-Group-Identifier".into(), group.clone()));
        lines.push(("Bag-Count".into(), format!("{k} of {n}")));
    }
    lines
        .into_iter()
        .map(|(k, v)| format!("{k}: {v}\n"))
        .collect()
}

/// A manifest: `<hex>  <path>` lines, sorted by path bytes.
pub fn manifest_txt<'a>(entries: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    let mut lines: Vec<(&str, &str)> = entries.into_iter().collect();
    lines.sort_by(|a, b| a.0.cmp(b.0));
    lines
        .into_iter()
        .map(|(path, hex)| format!("{hex}  {path}\n"))
        .collect()
}

/// Writes the tag files of a bag whose payload is `payload` (already under `bag_dir/data`);
/// `extra` are further tag files (croissant.json, release.json), listed in the tagmanifest.
/// Returns the tag files written (name, bytes), tagmanifest last.
pub fn write_tag_files(
    bag_dir: &Path,
    payload: &[Hashed],
    info: &BagInfo,
    extra: &[(&str, Vec<u8>)],
) -> Result<Vec<(String, u64)>, ReleaseError> {
    let octets: u64 = payload.iter().map(|h| h.digests.bytes).sum();
    let mut tags: Vec<(String, Vec<u8>)> = vec![
        ("bagit.txt".into(), BAGIT_TXT.as_bytes().to_vec()),
        (
            "bag-info.txt".into(),
            bag_info_txt(info, octets, payload.len()).into_bytes(),
        ),
        (
            "manifest-sha256.txt".into(),
            manifest_txt(
                payload
                    .iter()
                    .map(|h| (h.name.as_str(), h.digests.sha256.as_str())),
            )
            .into_bytes(),
        ),
        (
            "manifest-sha512.txt".into(),
            manifest_txt(
                payload
                    .iter()
                    .map(|h| (h.name.as_str(), h.digests.sha512.as_str())),
            )
            .into_bytes(),
        ),
    ];
    for (name, bytes) in extra {
        tags.push((name.to_string(), bytes.clone()));
    }
    let sums: Vec<(String, String)> = tags
        .iter()
        .map(|(n, b)| (n.clone(), digest_bytes(b).sha256))
        .collect();
    let tagmanifest = manifest_txt(sums.iter().map(|(n, h)| (n.as_str(), h.as_str())));
    tags.push(("tagmanifest-sha256.txt".into(), tagmanifest.into_bytes()));
    let mut written = Vec::new();
    for (name, bytes) in &tags {
        let p = bag_dir.join(name);
        std::fs::write(&p, bytes).map_err(ReleaseError::io(&p))?;
        written.push((name.clone(), bytes.len() as u64));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bag_info_lists_the_fields_in_order() {
        let info = BagInfo {
            source_organization: Some("Some Lab".into()),
            external_description: "Day and\nnight".into(),
            bagging_date: "2026-12-16".into(),
            external_identifier: "r-1.0.0".into(),
            software_agent: "irispath 0.1.0".into(),
            group: Some(("r-1.0.0".into(), 2, 3)),
        };
        assert_eq!(
            bag_info_txt(&info, 1234, 5),
            "Source-Organization: Some Lab\nExternal-Description: Day and night\nBagging-Date: 2026-12-16\nExternal-Identifier: r-1.0.0\nPayload-Oxum: 1234.5\nBag-Software-Agent: irispath 0.1.0\nBag-Group-Identifier: r-1.0.0\nBag-Count: 2 of 3\n"
        );
    }

    #[test]
    fn manifests_sort_by_bytes() {
        let m = manifest_txt([("data/b", "2"), ("data/B", "1"), ("data/a/x", "3")]);
        assert_eq!(m, "1  data/B\n3  data/a/x\n2  data/b\n");
    }
}
