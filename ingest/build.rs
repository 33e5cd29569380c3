//! Embeds the bundled message definitions under msgs/ (see msgs/README.md).
use std::fmt::Write as _;
use std::path::Path;

fn collect(dir: &Path, out: &mut Vec<(String, String)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "msg") {
            let rel = path
                .strip_prefix("msgs")
                .unwrap_or(&path)
                .to_string_lossy()
                .replace('\\', "/");
            let abs = std::fs::canonicalize(&path).unwrap_or(path.clone());
            out.push((rel, abs.to_string_lossy().into_owned()));
        }
    }
}

fn main() {
    println!("cargo:rerun-if-changed=msgs");
    let mut files = Vec::new();
    collect(Path::new("msgs"), &mut files);
    let mut code = String::from("/// (relative path, text) of every bundled definition.\npub static BUNDLED: &[(&str, &str)] = &[\n");
    for (rel, abs) in &files {
        let _ = writeln!(code, "    ({rel:?}, include_str!({abs:?})),");
    }
    code.push_str("];\n");
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap_or_else(|_| ".".into()));
    if let Err(e) = std::fs::write(out.join("bundled_msgs.rs"), code) {
        panic!("cannot write bundled_msgs.rs: {e}");
    }
}
