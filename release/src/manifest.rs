//! `release.toml`: the runs of a release (run.toml paths or globs relative to the file), its
//! dataset card fields, the layouts included and how the archives are cut. Checked against
//! schemas/release.schema.json with the converters' schema mechanism (every problem at once,
//! each with its key), then for meaning (a real calendar date).

use irispath_converters::run::schema::{toml_document, BundledSchema};
use irispath_converters::Problem;
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The release manifest schema (schemas/release.schema.json).
pub const RELEASE_SCHEMA: &str = include_str!("../../schemas/release.schema.json");

static SCHEMA: BundledSchema = BundledSchema::new(RELEASE_SCHEMA);

/// A layout of the release, in the order parts and folders are listed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Layout {
    KittiRaw,
    KittiOdometry,
    Nuscenes,
    Pairs,
    Labels,
    /// The fusion model's baseline costmaps of every pair, and the model.
    Costmaps,
}

impl Layout {
    /// The layouts of a release.toml that names none: every layout but `costmaps`, which
    /// trains a model (or needs one) and is asked for by name.
    pub const DEFAULT: [Layout; 5] = [
        Layout::KittiRaw,
        Layout::KittiOdometry,
        Layout::Nuscenes,
        Layout::Pairs,
        Layout::Labels,
    ];

    /// The name in release.toml, also the folder under `data/`.
    pub fn name(self) -> &'static str {
        match self {
            Layout::KittiRaw => "kitti-raw",
            Layout::KittiOdometry => "kitti-odometry",
            Layout::Nuscenes => "nuscenes",
            Layout::Pairs => "pairs",
            Layout::Labels => "labels",
            Layout::Costmaps => "costmaps",
        }
    }
}

/// How the release is cut into bags and archives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// One bag, one archive.
    #[default]
    None,
    /// One bag and archive per run.
    Run,
    /// One bag and archive per layout.
    Layout,
}

impl Split {
    /// The name in release.toml.
    pub fn name(self) -> &'static str {
        match self {
            Split::None => "none",
            Split::Run => "run",
            Split::Layout => "layout",
        }
    }
}

/// Compression of the archives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// `.tar`.
    #[default]
    None,
    /// `.tar.zst`, level [`crate::archive::ZSTD_LEVEL`], single-threaded.
    Zstd,
}

impl Compression {
    /// The name in release.toml.
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            Compression::Zstd => "zstd",
        }
    }
}

/// A creator of the dataset.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
pub struct Creator {
    pub name: String,
    pub affiliation: Option<String>,
    pub email: Option<String>,
    pub url: Option<String>,
}

/// A calendar date (the release date).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Date {
    pub year: i32,
    pub month: u32,
    pub day: u32,
}

impl Date {
    /// Parses `YYYY-MM-DD`, a real date of the proleptic Gregorian calendar.
    pub fn parse(s: &str) -> Option<Date> {
        let mut it = s.split('-');
        let year: i32 = it.next()?.parse().ok()?;
        let month: u32 = it.next()?.parse().ok()?;
        let day: u32 = it.next()?.parse().ok()?;
        if it.next().is_some() || !(1..=12).contains(&month) {
            return None;
        }
        let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
        let days = [
            31,
            if leap { 29 } else { 28 },
            31,
            30,
            31,
            30,
            31,
            31,
            30,
            31,
            30,
            31,
        ];
        (day >= 1 && day <= days[month as usize - 1]).then_some(Date { year, month, day })
    }

    /// Seconds since the Unix epoch at 00:00 UTC of the date (days from the civil date, Howard
    /// Hinnant's algorithm).
    pub fn unix_seconds(self) -> i64 {
        let (y, m) = if self.month <= 2 {
            (i64::from(self.year) - 1, i64::from(self.month) + 9)
        } else {
            (i64::from(self.year), i64::from(self.month) - 3)
        };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let doy = (153 * m + 2) / 5 + i64::from(self.day) - 1;
        let days = era * 146_097 + yoe * 365 + yoe / 4 - yoe / 100 + doy - 719_468;
        days * 86_400
    }
}

impl std::fmt::Display for Date {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:04}-{:02}-{:02}", self.year, self.month, self.day)
    }
}

#[derive(Deserialize)]
struct ReleaseSection {
    name: String,
    version: String,
    description: String,
    license: String,
    url: String,
    creators: Vec<Creator>,
    date_published: String,
    citation: Option<String>,
    #[serde(default)]
    keywords: Vec<String>,
}

#[derive(Deserialize, Default)]
struct LayoutsSection {
    include: Option<Vec<Layout>>,
}

#[derive(Deserialize, Default)]
struct ArchiveSection {
    #[serde(default)]
    split: Split,
    #[serde(default)]
    compression: Compression,
}

#[derive(Deserialize)]
struct Document {
    runs: Vec<String>,
    release: ReleaseSection,
    #[serde(default)]
    layouts: LayoutsSection,
    #[serde(default)]
    archive: ArchiveSection,
    #[serde(default)]
    costmaps: CostmapsSection,
}

/// `[costmaps]`: where the costmaps' model comes from and how the costmaps are cut. Without a
/// model, one is trained on the release's own pairs and labels with these options (the
/// defaults of `irispath train`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default)]
pub struct CostmapsSection {
    /// A model folder (`irispath train`'s output), relative to release.toml.
    pub model: Option<String>,
    /// Pixels between patches of the costmap grid.
    pub stride: usize,
    pub variant: String,
    pub fourier: bool,
    pub epochs: usize,
    pub batch: usize,
    pub lr: f64,
    pub weight_decay: f64,
    pub seed: u64,
    pub patch_px: usize,
    pub encoder_width: usize,
    pub fourier_m: usize,
    pub fourier_sigma: f64,
    pub patience: usize,
    pub val_block_s: f64,
    pub val_fraction: f64,
    pub ir_centred: bool,
}

impl Default for CostmapsSection {
    fn default() -> Self {
        CostmapsSection {
            model: None,
            stride: 32,
            variant: "fusion".into(),
            fourier: true,
            epochs: 20,
            batch: 16,
            lr: 1e-3,
            weight_decay: 0.01,
            seed: 0,
            patch_px: 64,
            encoder_width: 64,
            fourier_m: 16,
            fourier_sigma: 10.0,
            patience: 5,
            val_block_s: 5.0,
            val_fraction: 0.2,
            ir_centred: true,
        }
    }
}

/// A loaded, checked release manifest.
#[derive(Clone, Debug)]
pub struct ReleaseManifest {
    /// The manifest file.
    pub path: PathBuf,
    /// The run.toml paths or globs as written (relative to the manifest's folder).
    pub runs: Vec<String>,
    pub name: String,
    pub version: String,
    pub description: String,
    /// SPDX identifier.
    pub license: String,
    pub url: String,
    pub creators: Vec<Creator>,
    pub date_published: Date,
    pub citation: Option<String>,
    pub keywords: Vec<String>,
    /// The layouts included, in the enum's order.
    pub layouts: Vec<Layout>,
    pub split: Split,
    pub compression: Compression,
    /// `[costmaps]` (its defaults when absent).
    pub costmaps: CostmapsSection,
    /// The document as checked (JSON, keys sorted): hashed into release.json's options hash.
    pub document: Value,
}

impl ReleaseManifest {
    /// Reads and checks `path`; on failure, every problem found.
    pub fn load(path: &Path) -> Result<ReleaseManifest, Vec<Problem>> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            vec![Problem::new(
                path.display().to_string(),
                format!("a readable release manifest ({e})"),
            )]
        })?;
        ReleaseManifest::parse(&text, path)
    }

    /// Parses manifest text; `path` locates it (runs are relative to its folder).
    pub fn parse(text: &str, path: &Path) -> Result<ReleaseManifest, Vec<Problem>> {
        let json = toml_document(text)?;
        let problems = SCHEMA.check(&json, "");
        if !problems.is_empty() {
            return Err(problems);
        }
        let doc: Document = serde_json::from_value(json.clone()).map_err(|e| {
            vec![Problem::new(
                "(document)",
                format!("a release manifest ({e})"),
            )]
        })?;
        let date = Date::parse(&doc.release.date_published).ok_or_else(|| {
            vec![Problem::new(
                "release.date_published",
                format!(
                    "a calendar date YYYY-MM-DD, found `{}`",
                    doc.release.date_published
                ),
            )]
        })?;
        let mut layouts = doc
            .layouts
            .include
            .unwrap_or_else(|| Layout::DEFAULT.to_vec());
        layouts.sort();
        layouts.dedup();
        if layouts.contains(&Layout::Costmaps) && !layouts.contains(&Layout::Pairs) {
            return Err(vec![Problem::new(
                "layouts.include",
                "`pairs` beside `costmaps` (the costmaps are of the pairs' images, which the release carries)",
            )]);
        }
        Ok(ReleaseManifest {
            path: path.to_path_buf(),
            runs: doc.runs,
            name: doc.release.name,
            version: doc.release.version,
            description: doc.release.description,
            license: doc.release.license,
            url: doc.release.url,
            creators: doc.release.creators,
            date_published: date,
            citation: doc.release.citation,
            keywords: doc.release.keywords,
            layouts,
            split: doc.archive.split,
            compression: doc.archive.compression,
            costmaps: doc.costmaps,
            document: json,
        })
    }

    /// The folder of the manifest (run paths resolve against it).
    pub fn base(&self) -> PathBuf {
        match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }

    /// `<name>-<version>`: the bag of an unsplit release, the prefix of every part.
    pub fn bag_name(&self) -> String {
        format!("{}-{}", self.name, self.version)
    }

    /// Whether a layout is included.
    pub fn includes(&self, l: Layout) -> bool {
        self.layouts.contains(&l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
runs = ["runs/*.toml"]
[release]
name = "irispath-copernicus"
version = "1.0.0"
description = "Day and night drives"
license = "CC-BY-4.0"
url = "https://example.org/irispath"
creators = [{ name = "A. Maintainer", affiliation = "Some Lab" }]
date_published = 2026-12-16
"#;

    #[test]
    fn the_example_release_parses() {
        let text = include_str!("../../manifests/example-release.toml");
        let m = ReleaseManifest::parse(text, Path::new("manifests/example-release.toml"))
            .expect("the example is valid");
        assert_eq!(m.layouts, Layout::DEFAULT.to_vec());
    }

    #[test]
    fn schema_compiles() {
        assert!(SCHEMA.compiles());
    }

    #[test]
    fn a_toml_date_is_accepted_and_defaults_apply() {
        let m = ReleaseManifest::parse(GOOD, Path::new("/x/release.toml")).expect("parses");
        assert_eq!(m.date_published.to_string(), "2026-12-16");
        assert_eq!(m.layouts, Layout::DEFAULT.to_vec());
        assert_eq!(m.split, Split::None);
        assert_eq!(m.compression, Compression::None);
        assert_eq!(m.bag_name(), "irispath-copernicus-1.0.0");
        assert_eq!(m.date_published.unix_seconds(), 1_797_379_200);
    }

    #[test]
    fn every_problem_is_reported_with_its_key() {
        let bad = r#"
runs = []
[release]
name = "bad name%"
version = "1.0.0"
license = "CC-BY-4.0"
url = "ftp://x"
creators = []
date_published = "16/12/2026"
[archive]
split = "drive"
"#;
        let p = ReleaseManifest::parse(bad, Path::new("release.toml")).expect_err("refused");
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        for k in [
            "runs",
            "release.name",
            "release.url",
            "release.creators",
            "release.date_published",
            "archive.split",
        ] {
            assert!(keys.contains(&k), "{k} missing in {p:?}");
        }
        assert!(
            p.iter()
                .any(|x| x.key == "release" && x.message.contains("description")),
            "{p:?}"
        );
    }

    #[test]
    fn costmaps_are_asked_for_by_name_and_need_the_pairs() {
        let text = format!(
            "{GOOD}[layouts]\ninclude = [\"pairs\", \"labels\", \"costmaps\"]\n[costmaps]\nstride = 16\nepochs = 2\n"
        );
        let m = ReleaseManifest::parse(&text, Path::new("r.toml")).expect("parses");
        assert_eq!(
            m.layouts,
            [Layout::Pairs, Layout::Labels, Layout::Costmaps].to_vec()
        );
        assert_eq!((m.costmaps.stride, m.costmaps.epochs), (16, 2));
        assert_eq!(m.costmaps.patch_px, 64, "train's default");
        let text = format!("{GOOD}[layouts]\ninclude = [\"labels\", \"costmaps\"]\n");
        let p = ReleaseManifest::parse(&text, Path::new("r.toml")).expect_err("refused");
        assert_eq!(p[0].key, "layouts.include");
        assert!(p[0].message.contains("pairs"), "{p:?}");
        let text = format!("{GOOD}[costmaps]\nstride = 0\nvariant = \"thermal\"\n");
        let p = ReleaseManifest::parse(&text, Path::new("r.toml")).expect_err("refused");
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert!(
            keys.contains(&"costmaps.stride") && keys.contains(&"costmaps.variant"),
            "{p:?}"
        );
    }

    #[test]
    fn impossible_dates_are_refused() {
        let text = GOOD.replace("2026-12-16", "\"2026-02-30\"");
        let p = ReleaseManifest::parse(&text, Path::new("r.toml")).expect_err("refused");
        assert_eq!(p[0].key, "release.date_published");
        assert_eq!(Date::parse("2024-02-29").map(|d| d.day), Some(29));
        assert!(Date::parse("2023-02-29").is_none());
    }
}
