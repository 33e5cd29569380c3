//! BagIt 1.0 (RFC 8493) checks on a bag's file list: bagit.txt, bag-info.txt (Payload-Oxum),
//! the payload manifests (line syntax, UTF-8, completeness, checksums) and the tag manifests.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use super::hashing::{Algorithm, Digests};
use super::report::{check, Problems};

/// The payload folder.
pub const DATA: &str = "data/";
/// The declaration.
pub const BAGIT_TXT: &str = "bagit.txt";
/// The metadata.
pub const BAG_INFO: &str = "bag-info.txt";
/// BagIt versions accepted: the RFC's, and the one bagit-python writes.
const VERSIONS: [&str; 2] = ["1.0", "0.97"];
/// The payload manifests an irispath release carries.
const REQUIRED_MANIFESTS: [Algorithm; 2] = [Algorithm::Sha256, Algorithm::Sha512];
/// The tag manifest an irispath release carries.
const REQUIRED_TAGMANIFEST: Algorithm = Algorithm::Sha256;

/// One file of the bag.
#[derive(Clone, Debug)]
pub struct BagFile {
    /// Bytes.
    pub size: u64,
    /// Its digests (None with `--fast`, or when it could not be read).
    pub digests: Option<Digests>,
}

/// A bag as the checks see it: every regular file by path relative to the bag, and the bytes
/// of its tag files (the files outside data/).
#[derive(Debug, Default)]
pub struct Bag {
    /// Every regular file.
    pub files: BTreeMap<String, BagFile>,
    /// The bytes of the tag files.
    pub tags: BTreeMap<String, Arc<[u8]>>,
}

impl Bag {
    /// Payload files and bytes.
    pub fn payload(&self) -> (u64, u64) {
        self.files
            .iter()
            .filter(|(p, _)| p.starts_with(DATA))
            .fold((0, 0), |(n, b), (_, f)| (n + 1, b + f.size))
    }
}

/// What bag-info.txt says that other checks use.
#[derive(Clone, Debug, Default)]
pub struct BagInfo {
    /// Payload-Oxum: (octets, files).
    pub oxum: Option<(u64, u64)>,
    /// Bag-Group-Identifier.
    pub group: Option<String>,
    /// Bag-Count "K of N" (N None for "?").
    pub count: Option<(u64, Option<u64>)>,
}

/// Runs every BagIt check; `fast` leaves out the checksums.
pub fn check_bag(bag: &Bag, fast: bool, p: &mut Problems) -> BagInfo {
    check_bagit_txt(bag, p);
    let info = check_bag_info(bag, p);
    check_oxum(bag, &info, p);
    check_payload_manifests(bag, fast, p);
    check_tagmanifests(bag, fast, p);
    info
}

fn tag_text<'a>(bag: &'a Bag, name: &str, check: &str, p: &mut Problems) -> Option<&'a str> {
    let Some(bytes) = bag.tags.get(name) else {
        let why = if bag.files.contains_key(name) {
            "too large to read"
        } else {
            "missing"
        };
        p.add(check, name, format!("required tag file {why}"));
        return None;
    };
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        p.add(
            check,
            name,
            "starts with a UTF-8 byte order mark (the RFC forbids it)",
        );
    }
    match std::str::from_utf8(bytes) {
        Ok(text) => Some(text.strip_prefix('\u{feff}').unwrap_or(text)),
        Err(e) => {
            p.add(check, name, format!("not UTF-8 ({e})"));
            None
        }
    }
}

/// Lines ending in LF, CR LF or CR (RFC 8493 2.1); the last may lack its ending.
fn lines(text: &str) -> Vec<&str> {
    let mut out: Vec<&str> = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    if out.last() == Some(&"") {
        out.pop();
    }
    out
}

fn check_bagit_txt(bag: &Bag, p: &mut Problems) {
    let Some(text) = tag_text(bag, BAGIT_TXT, check::BAGIT_TXT, p) else {
        return;
    };
    let lines = lines(text);
    let version = lines
        .first()
        .and_then(|l| l.strip_prefix("BagIt-Version: "));
    match version {
        Some(v) if VERSIONS.contains(&v) => {}
        _ => p.add(
            check::BAGIT_TXT,
            BAGIT_TXT,
            format!(
                "first line must be 'BagIt-Version: 1.0', found {:?}",
                lines.first().copied().unwrap_or("")
            ),
        ),
    }
    if lines.get(1).copied() != Some("Tag-File-Character-Encoding: UTF-8") {
        p.add(
            check::BAGIT_TXT,
            BAGIT_TXT,
            format!(
                "second line must be 'Tag-File-Character-Encoding: UTF-8', found {:?}",
                lines.get(1).copied().unwrap_or("")
            ),
        );
    }
    if lines.len() > 2 {
        p.add(
            check::BAGIT_TXT,
            BAGIT_TXT,
            format!("exactly two lines, found {}", lines.len()),
        );
    }
}

/// `Label: value` lines, continued by lines starting with whitespace.
fn parse_labels(text: &str, name: &str, check: &str, p: &mut Problems) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = Vec::new();
    for (i, line) in lines(text).into_iter().enumerate() {
        if line.starts_with(' ') || line.starts_with('\t') {
            match out.last_mut() {
                Some((_, value)) => {
                    value.push(' ');
                    value.push_str(line.trim());
                }
                None => p.add(
                    check,
                    name,
                    format!("line {}: a continuation line first", i + 1),
                ),
            }
            continue;
        }
        match line.split_once(':') {
            Some((label, value)) if !label.is_empty() && !label.trim().is_empty() => {
                out.push((label.to_string(), value.trim().to_string()))
            }
            _ => p.add(
                check,
                name,
                format!("line {}: not a 'Label: value' line: {line:?}", i + 1),
            ),
        }
    }
    out
}

fn check_bag_info(bag: &Bag, p: &mut Problems) -> BagInfo {
    let mut info = BagInfo::default();
    let Some(text) = tag_text(bag, BAG_INFO, check::BAG_INFO, p) else {
        return info;
    };
    let labels = parse_labels(text, BAG_INFO, check::BAG_INFO, p);
    let once = |label: &str, p: &mut Problems| -> Option<String> {
        let values: Vec<&String> = labels
            .iter()
            .filter(|(l, _)| l.eq_ignore_ascii_case(label))
            .map(|(_, v)| v)
            .collect();
        if values.len() > 1 {
            p.add(
                check::BAG_INFO,
                BAG_INFO,
                format!("{label} at most once, found {} times", values.len()),
            );
        }
        values.first().map(|v| v.to_string())
    };
    if let Some(oxum) = once("Payload-Oxum", p) {
        match parse_oxum(&oxum) {
            Some(parsed) => info.oxum = Some(parsed),
            None => p.add(
                check::PAYLOAD_OXUM,
                BAG_INFO,
                format!("Payload-Oxum must be <octets>.<files>, found {oxum:?}"),
            ),
        }
    } else {
        p.add(check::PAYLOAD_OXUM, BAG_INFO, "no Payload-Oxum");
    }
    info.group = once("Bag-Group-Identifier", p);
    if let Some(count) = once("Bag-Count", p) {
        match parse_count(&count) {
            Some(parsed) => info.count = Some(parsed),
            None => p.add(
                check::BAG_INFO,
                BAG_INFO,
                format!("Bag-Count must be 'K of N' with 1 <= K <= N, found {count:?}"),
            ),
        }
    }
    info
}

/// `<octets>.<files>`, both decimal.
pub fn parse_oxum(text: &str) -> Option<(u64, u64)> {
    let (octets, files) = text.trim().split_once('.')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if !digits(octets) || !digits(files) {
        return None;
    }
    Some((octets.parse().ok()?, files.parse().ok()?))
}

fn parse_count(text: &str) -> Option<(u64, Option<u64>)> {
    let (k, n) = text.split_once(" of ")?;
    let k: u64 = k.trim().parse().ok()?;
    let n = match n.trim() {
        "?" => None,
        n => Some(n.parse::<u64>().ok()?),
    };
    (k >= 1 && n.is_none_or(|n| k <= n)).then_some((k, n))
}

fn check_oxum(bag: &Bag, info: &BagInfo, p: &mut Problems) {
    let Some((octets, files)) = info.oxum else {
        return;
    };
    let (found_files, found_octets) = bag.payload();
    if (octets, files) != (found_octets, found_files) {
        p.add(
            check::PAYLOAD_OXUM,
            BAG_INFO,
            format!(
                "Payload-Oxum says {octets}.{files}, the payload is {found_octets}.{found_files} ({found_octets} bytes in {found_files} files)"
            ),
        );
    }
}

/// A manifest's entries: path (decoded) -> (line, hex digest lowercased).
type Entries = BTreeMap<String, (usize, String)>;

/// Decodes the percent-encoding of CR, LF and '%' (RFC 8493 2.1.3).
fn decode_path(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    let mut rest = raw;
    while let Some(i) = rest.find('%') {
        out.push_str(&rest[..i]);
        let code = rest.get(i + 1..i + 3).map(|c| c.to_ascii_uppercase());
        match code.as_deref() {
            Some("0D") => out.push('\r'),
            Some("0A") => out.push('\n'),
            Some("25") => out.push('%'),
            _ => {
                out.push('%');
                rest = &rest[i + 1..];
                continue;
            }
        }
        rest = &rest[i + 3..];
    }
    out.push_str(rest);
    out
}

/// Why a manifest path cannot be a path inside the bag.
fn unsafe_path(path: &str) -> Option<&'static str> {
    if path.is_empty() {
        Some("an empty path")
    } else if path.starts_with('/') {
        Some("an absolute path")
    } else if path.contains('\\') {
        Some("a '\\' separator")
    } else if path.split('/').any(|c| c == "..") {
        Some("a '..' component")
    } else if path.split('/').any(|c| c.is_empty() || c == ".") {
        Some("an empty or '.' component")
    } else {
        None
    }
}

fn parse_manifest(
    bag: &Bag,
    name: &str,
    algorithm: Algorithm,
    check: &str,
    p: &mut Problems,
) -> Option<Entries> {
    let text = tag_text(bag, name, check, p)?;
    let mut entries = Entries::new();
    for (i, line) in lines(text).into_iter().enumerate() {
        let number = i + 1;
        let Some(split) = line.find([' ', '\t']) else {
            p.add(
                check,
                name,
                format!("line {number}: not '<checksum> <path>': {line:?}"),
            );
            continue;
        };
        let (digest, rest) = line.split_at(split);
        let raw = rest.trim_start_matches([' ', '\t']);
        if digest.len() != algorithm.hex_len() || !digest.bytes().all(|b| b.is_ascii_hexdigit()) {
            p.add(
                check,
                name,
                format!(
                    "line {number}: {} hex digits of {} expected, found {digest:?}",
                    algorithm.hex_len(),
                    algorithm.name()
                ),
            );
            continue;
        }
        let path = decode_path(raw);
        if let Some(why) = unsafe_path(&path) {
            p.add(check, name, format!("line {number}: {path:?} is {why}"));
            continue;
        }
        if let Some((first, _)) = entries.get(&path) {
            p.add(
                check,
                name,
                format!("line {number}: {path:?} listed again (first on line {first})"),
            );
            continue;
        }
        entries.insert(path, (number, digest.to_ascii_lowercase()));
    }
    Some(entries)
}

/// Top-level files named `<prefix><alg>.txt`, with their algorithm (None: unsupported).
fn manifests_named(bag: &Bag, prefix: &str) -> Vec<(String, Option<Algorithm>)> {
    bag.files
        .keys()
        .filter(|path| !path.contains('/'))
        .filter_map(|path| {
            let alg = path.strip_prefix(prefix)?.strip_suffix(".txt")?;
            Some((path.clone(), Algorithm::from_name(alg)))
        })
        .collect()
}

fn check_payload_manifests(bag: &Bag, fast: bool, p: &mut Problems) {
    let manifests = manifests_named(bag, "manifest-");
    for required in REQUIRED_MANIFESTS {
        if !manifests.iter().any(|(_, a)| *a == Some(required)) {
            p.add(
                check::MANIFESTS,
                &format!("manifest-{}.txt", required.name()),
                "missing (a release lists every payload file in sha256 and sha512)",
            );
        }
    }
    for (name, algorithm) in manifests {
        let Some(algorithm) = algorithm else {
            p.add(
                check::MANIFESTS,
                &name,
                "an algorithm this validator does not compute (sha256, sha512 only)",
            );
            continue;
        };
        let Some(entries) = parse_manifest(bag, &name, algorithm, check::MANIFESTS, p) else {
            continue;
        };
        for (path, (line, digest)) in &entries {
            if !path.starts_with(DATA) {
                p.add(
                    check::MANIFESTS,
                    &name,
                    format!("line {line}: {path:?} is outside data/"),
                );
                continue;
            }
            let Some(file) = bag.files.get(path) else {
                p.add(
                    check::COMPLETENESS,
                    path,
                    format!("listed in {name} (line {line}) but not in the bag"),
                );
                continue;
            };
            if fast {
                continue;
            }
            match &file.digests {
                Some(d) if d.hex(algorithm) == *digest => {}
                Some(d) => p.add(
                    check::CHECKSUMS,
                    path,
                    format!(
                        "{} {} in the bag, {digest} in {name}",
                        algorithm.name(),
                        d.hex(algorithm)
                    ),
                ),
                None => p.add(
                    check::CHECKSUMS,
                    path,
                    format!("could not be read to compute its {}", algorithm.name()),
                ),
            }
        }
        for path in bag.files.keys().filter(|p| p.starts_with(DATA)) {
            if !entries.contains_key(path) {
                p.add(
                    check::COMPLETENESS,
                    path,
                    format!("a payload file not listed in {name}"),
                );
            }
        }
    }
}

fn check_tagmanifests(bag: &Bag, fast: bool, p: &mut Problems) {
    let manifests = manifests_named(bag, "tagmanifest-");
    if !manifests
        .iter()
        .any(|(_, a)| *a == Some(REQUIRED_TAGMANIFEST))
    {
        p.add(
            check::TAGMANIFEST,
            &format!("tagmanifest-{}.txt", REQUIRED_TAGMANIFEST.name()),
            "missing (a release lists its tag files in it)",
        );
    }
    let tag_files: BTreeSet<&String> = bag
        .files
        .keys()
        .filter(|path| !path.starts_with(DATA) && !path.starts_with("tagmanifest-"))
        .collect();
    for (name, algorithm) in manifests {
        let Some(algorithm) = algorithm else {
            p.add(
                check::TAGMANIFEST,
                &name,
                "an algorithm this validator does not compute (sha256, sha512 only)",
            );
            continue;
        };
        let Some(entries) = parse_manifest(bag, &name, algorithm, check::TAGMANIFEST, p) else {
            continue;
        };
        for (path, (line, digest)) in &entries {
            if path.starts_with(DATA) {
                p.add(
                    check::TAGMANIFEST,
                    &name,
                    format!("line {line}: {path:?} is a payload file"),
                );
                continue;
            }
            if !bag.files.contains_key(path) {
                p.add(
                    check::TAGMANIFEST,
                    path,
                    format!("listed in {name} (line {line}) but not in the bag"),
                );
                continue;
            }
            if fast {
                continue;
            }
            let Some(bytes) = bag.tags.get(path) else {
                p.add(check::TAGMANIFEST, path, "a tag file too large to read");
                continue;
            };
            let found = Digests::of(bytes).hex(algorithm);
            if found != *digest {
                p.add(
                    check::TAGMANIFEST,
                    path,
                    format!(
                        "{} {found} in the bag, {digest} in {name}",
                        algorithm.name()
                    ),
                );
            }
        }
        for path in &tag_files {
            if !entries.contains_key(path.as_str()) {
                p.add(
                    check::TAGMANIFEST,
                    path,
                    format!("a tag file not listed in {name}"),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oxum_and_paths() {
        assert_eq!(parse_oxum("12.3"), Some((12, 3)));
        assert_eq!(parse_oxum("12"), None);
        assert_eq!(parse_oxum("1.x"), None);
        assert_eq!(decode_path("data/a%25b%0Ac"), "data/a%b\nc");
        assert!(unsafe_path("data/../x").is_some());
        assert!(unsafe_path("/data/x").is_some());
        assert!(unsafe_path("data/x").is_none());
        assert_eq!(parse_count("2 of 3"), Some((2, Some(3))));
        assert_eq!(parse_count("4 of 3"), None);
    }
}
