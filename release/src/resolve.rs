//! The runs of a release: each `runs` entry is a run.toml path or a glob, relative to
//! release.toml; a glob's matches are sorted by the bytes of their paths; the resulting order
//! numbers the KITTI drives (from 1) and sequences (from 0).

use crate::manifest::ReleaseManifest;
use irispath_converters::Problem;
use std::path::{Path, PathBuf};

/// One run of the release, in release order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReleaseRun {
    /// Position in the release (0-based).
    pub index: usize,
    /// The run.toml.
    pub manifest: PathBuf,
    /// The `runs` entry it came from (`runs[1]`).
    pub key: String,
}

impl ReleaseRun {
    /// The KITTI raw drive number (`_drive_NNNN_`).
    pub fn drive(&self) -> u32 {
        self.index as u32 + 1
    }

    /// The KITTI odometry sequence number.
    pub fn sequence(&self) -> u32 {
        self.index as u32
    }
}

fn is_glob(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

/// The run manifests of the release in release order; every problem at once (no match, a
/// missing file, the same run.toml twice).
pub fn resolve_runs(m: &ReleaseManifest) -> Result<Vec<ReleaseRun>, Vec<Problem>> {
    let base = m.base();
    let mut problems = Vec::new();
    let mut found: Vec<(PathBuf, String)> = Vec::new();
    for (i, entry) in m.runs.iter().enumerate() {
        let key = format!("runs[{i}]");
        let joined = base.join(entry);
        if is_glob(entry) {
            // The folder is taken literally (it may hold `[` or `*`), the entry as a glob.
            let pattern = format!("{}/{entry}", glob::Pattern::escape(&base.to_string_lossy()));
            match glob::glob(&pattern) {
                Err(e) => problems.push(Problem::new(&key, format!("a valid glob ({e})"))),
                Ok(paths) => {
                    let mut matches: Vec<PathBuf> = paths
                        .filter_map(Result::ok)
                        .filter(|p| p.is_file())
                        .collect();
                    matches.sort_by(|a, b| a.as_os_str().cmp(b.as_os_str()));
                    if matches.is_empty() {
                        problems.push(Problem::new(
                            &key,
                            format!("a glob matching run manifests, `{entry}` matches none"),
                        ));
                    }
                    found.extend(matches.into_iter().map(|p| (p, key.clone())));
                }
            }
        } else if joined.is_file() {
            found.push((joined, key));
        } else {
            problems.push(Problem::new(
                &key,
                format!("an existing run manifest, `{}` not found", joined.display()),
            ));
        }
    }
    let mut seen: Vec<(PathBuf, &str)> = Vec::new();
    for (p, key) in &found {
        let canonical = canonical(p);
        if let Some((_, first)) = seen.iter().find(|(c, _)| *c == canonical) {
            problems.push(Problem::new(
                key.as_str(),
                format!(
                    "each run once, `{}` is already listed by {first}",
                    p.display()
                ),
            ));
        } else {
            seen.push((canonical, key));
        }
    }
    if !problems.is_empty() {
        problems.sort();
        return Err(problems);
    }
    Ok(found
        .into_iter()
        .enumerate()
        .map(|(index, (manifest, key))| ReleaseRun {
            index,
            manifest,
            key,
        })
        .collect())
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// `path` relative to `base`, `/`-separated (with `..` where it lies outside): how release.json
/// names inputs without the machine's absolute paths.
pub fn relative_name(base: &Path, path: &Path) -> String {
    let (b, p) = (canonical(base), canonical(path));
    let bc: Vec<_> = b.components().collect();
    let pc: Vec<_> = p.components().collect();
    let common = bc.iter().zip(&pc).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".into(); bc.len() - common];
    parts.extend(
        pc[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    parts.join("/")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(dir: &Path, runs: &[&str]) -> ReleaseManifest {
        let text = format!(
            "runs = {runs:?}\n[release]\nname = \"r\"\nversion = \"1\"\ndescription = \"d\"\nlicense = \"CC0-1.0\"\nurl = \"https://x.org\"\ncreators = [{{ name = \"n\" }}]\ndate_published = 2026-01-02\n"
        );
        ReleaseManifest::parse(&text, &dir.join("release.toml")).expect("manifest")
    }

    #[test]
    fn listed_order_then_sorted_glob_matches() {
        let d = tempfile::tempdir().expect("tmp");
        std::fs::create_dir_all(d.path().join("runs")).expect("mkdir");
        for n in ["b.toml", "a.toml", "c.toml", "z.toml"] {
            std::fs::write(d.path().join("runs").join(n), "").expect("write");
        }
        let m = manifest(d.path(), &["runs/z.toml", "runs/[abc].toml"]);
        let runs = resolve_runs(&m).expect("resolves");
        let names: Vec<String> = runs
            .iter()
            .map(|r| relative_name(d.path(), &r.manifest))
            .collect();
        assert_eq!(
            names,
            ["runs/z.toml", "runs/a.toml", "runs/b.toml", "runs/c.toml"]
        );
        assert_eq!((runs[1].drive(), runs[1].sequence()), (2, 1));
        assert_eq!(runs[3].key, "runs[1]");
    }

    #[test]
    fn the_folder_of_the_manifest_is_no_glob() {
        let d = tempfile::tempdir().expect("tmp");
        let base = d.path().join("odd [x]*");
        std::fs::create_dir_all(&base).expect("mkdir");
        std::fs::write(base.join("a.toml"), "").expect("write");
        let runs = resolve_runs(&manifest(&base, &["*.toml"])).expect("resolves");
        assert_eq!(runs.len(), 1);
    }

    #[test]
    fn every_problem_is_reported() {
        let d = tempfile::tempdir().expect("tmp");
        std::fs::write(d.path().join("a.toml"), "").expect("write");
        let m = manifest(
            d.path(),
            &["missing.toml", "*.nothing", "a.toml", "./a.toml"],
        );
        let p = resolve_runs(&m).expect_err("refused");
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["runs[0]", "runs[1]", "runs[3]"], "{p:?}");
    }

    #[test]
    fn relative_names_climb_out() {
        let d = tempfile::tempdir().expect("tmp");
        std::fs::create_dir_all(d.path().join("a/b")).expect("mkdir");
        std::fs::write(d.path().join("x.bag"), "").expect("write");
        assert_eq!(
            relative_name(&d.path().join("a/b"), &d.path().join("x.bag")),
            "../../x.bag"
        );
    }
}
