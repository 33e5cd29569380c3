//! Entry points of the fuzz targets (`fuzz/`, libFuzzer) and of the stable test that replays
//! their corpora (`tests/fuzz_corpus.rs`). Each takes arbitrary bytes, opens or parses them
//! the way the tools do, reads everything (every unit, every message decoded against its
//! definition and rendered as JSON) and ignores the errors: any panic, hang or unbounded
//! allocation is a bug of the library.
//!
//! Not part of the API.

use crate::bag1::Bag1Reader;
use crate::codec::{decode, message_json, value_json, Encoding};
use crate::container::Container;
use crate::inspect::inspect;
use crate::mcapfile::McapReader;
use crate::msgdef::{parse_definition, DefinitionFormat, Dialect, Registry, Schema, TypeName};
use crate::recording::{Loss, Recording};
use crate::rosbag2::{BagMetadata, Db3Reader};
use std::path::PathBuf;
use std::sync::OnceLock;

/// The names of the targets, as the fuzz binaries and corpus folders are called.
pub const TARGETS: &[&str] = &[
    "bag1",
    "mcap",
    "metadata",
    "db3",
    "ros1_decode",
    "cdr_decode",
    "msg",
    "idl",
];

/// Runs the target `name` on `data` (for the corpus replay); false for an unknown name.
pub fn run(name: &str, data: &[u8]) -> bool {
    match name {
        "bag1" => bag1(data),
        "mcap" => mcap(data),
        "metadata" => metadata(data),
        "db3" => db3(data),
        "ros1_decode" => ros1_decode(data),
        "cdr_decode" => cdr_decode(data),
        "msg" => msg(data),
        "idl" => idl(data),
        _ => return false,
    }
    true
}

/// The committed corpus files of a target (`fuzz/corpus/<target>/`, beside this crate), sorted;
/// the error names the folder.
pub fn corpus_files(target: &str) -> Result<Vec<PathBuf>, String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: an empty corpus", dir.display()));
    }
    Ok(files)
}

fn registry() -> &'static Registry {
    static REGISTRY: OnceLock<Registry> = OnceLock::new();
    REGISTRY.get_or_init(Registry::bundled)
}

/// A scratch file of this process, on tmpfs when there is one (one folder per process, so
/// parallel fuzzing jobs do not share it). The file and its folder are removed when the guard
/// drops, so no run leaves a folder behind (a `static` one would never be removed).
struct Scratch {
    path: PathBuf,
}

impl Scratch {
    fn write(name: &str, data: &[u8]) -> Option<Scratch> {
        let base = if std::path::Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        let dir = base.join(format!("irispath-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).ok()?;
        let scratch = Scratch {
            path: dir.join(name),
        };
        std::fs::write(&scratch.path, data).ok()?;
        Some(scratch)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
        if let Some(dir) = self.path.parent() {
            let _ = std::fs::remove_dir(dir);
        }
    }
}

/// Reads a whole opened file: the inspect pass with verification (every unit, every message
/// decoded), the file checks, then the time-ordered stream with every message decoded and
/// rendered as JSON.
fn read_all(container: Box<dyn Container>, losses: Vec<Loss>, salvage: bool) {
    let _ = container.summary();
    let _ = container.verify_integrity();
    let rec = Recording::from_containers(vec![container], losses, registry(), salvage);
    let _ = rec.indexed_counts();
    let _ = inspect(&rec, true);
    let mut messages = rec.messages(None);
    for m in messages.by_ref() {
        let Ok(m) = m else { break };
        let c = m.connection;
        let Ok(schema) = &c.schema else { continue };
        if let Ok(v) = decode(schema, &m.data, c.info.encoding) {
            let _ = message_json(schema, &v, m.log_time_ns);
        }
    }
    let _ = messages.losses();
}

/// Opens a file both ways (strict, then with salvage) and reads what opens.
fn open_both(open: impl Fn(bool) -> Option<(Box<dyn Container>, Vec<Loss>)>) {
    for salvage in [false, true] {
        if let Some((c, losses)) = open(salvage) {
            read_all(c, losses, salvage);
        }
    }
}

/// A ROS1 bag: the reader (version line, bag header, index or scanning, every record header
/// and chunk) and everything it reads.
pub fn bag1(data: &[u8]) {
    let Some(scratch) = Scratch::write("input.bag", data) else {
        return;
    };
    let path = &scratch.path;
    open_both(|salvage| {
        let r = Bag1Reader::open(path, salvage).ok()?;
        let losses = r.losses().to_vec();
        Some((Box::new(r) as Box<dyn Container>, losses))
    });
}

/// An MCAP file, as a plain MCAP and as a ROS2 bag's storage file.
pub fn mcap(data: &[u8]) {
    let Some(scratch) = Scratch::write("input.mcap", data) else {
        return;
    };
    let path = &scratch.path;
    open_both(|salvage| {
        let (r, losses) = McapReader::open(path, salvage, salvage).ok()?;
        Some((Box::new(r) as Box<dyn Container>, losses))
    });
}

/// A ROS2 bag's metadata.yaml text.
pub fn metadata(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    if let Ok(m) = BagMetadata::parse(&text) {
        let _ = (m.file_compressed(), m.message_compressed());
    }
}

/// A rosbag2 sqlite3 file. The first byte chooses the mode: bit 0 set, every message is a
/// zstd frame (MESSAGE compression); bit 1 set, the file is a zstd-compressed `.db3.zstd`
/// (FILE compression). The rest is the file.
pub fn db3(data: &[u8]) {
    let Some((&mode, file)) = data.split_first() else {
        return;
    };
    let name = if mode & 2 != 0 {
        "input.db3.zstd"
    } else {
        "input.db3"
    };
    let Some(scratch) = Scratch::write(name, file) else {
        return;
    };
    let path = &scratch.path;
    if let Ok(r) = Db3Reader::open(path, mode & 1 != 0) {
        read_all(Box::new(r), Vec::new(), false);
    }
}

/// Splits a decoder input: the definition text before the first NUL byte, the payload after.
/// A text starting with `@pkg/Name` names the root type on that first line (the bundled
/// definitions resolve it and what it uses); the lines after it are carried definitions.
/// Otherwise the whole text defines the root type `fuzz/Root` (`MSG:` sections allowed).
fn split_decoder_input(data: &[u8], dialect: Dialect) -> (TypeName, String, &[u8]) {
    let cut = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    let text = String::from_utf8_lossy(&data[..cut]).into_owned();
    let payload = data.get(cut + 1..).unwrap_or_default();
    let default_root = match dialect {
        Dialect::Ros1 => "fuzz/Root",
        Dialect::Ros2 => "fuzz/msg/Root",
    };
    if let Some(rest) = text.strip_prefix('@') {
        let (first, body) = rest.split_once('\n').unwrap_or((rest, ""));
        if let Some(root) = TypeName::parse(first.trim()) {
            return (root, body.to_string(), payload);
        }
    }
    let root = TypeName::parse(default_root).unwrap_or_else(|| TypeName::new("fuzz", "Root"));
    (root, text, payload)
}

fn decode_with(data: &[u8], dialect: Dialect, encoding: Encoding) {
    let (root, text, payload) = split_decoder_input(data, dialect);
    let format = if text.trim_start().starts_with("module") || text.contains("\nmodule ") {
        DefinitionFormat::Idl
    } else {
        DefinitionFormat::Msg
    };
    let carried = if text.trim().is_empty() {
        Vec::new()
    } else {
        match parse_definition(&root, &text, format, dialect) {
            Ok(defs) => defs,
            Err(_) => return,
        }
    };
    let Ok(schema) = Schema::compile(&root, &carried, registry(), dialect) else {
        return;
    };
    let _ = schema.shape();
    if let Ok(v) = decode(&schema, payload, encoding) {
        let _ = value_json(&schema, &v);
        let _ = message_json(&schema, &v, 0);
    }
}

/// A ROS1 definition and a ROS1-serialised payload (see [`split_decoder_input`]).
pub fn ros1_decode(data: &[u8]) {
    decode_with(data, Dialect::Ros1, Encoding::Ros1);
}

/// A ROS2 definition (`.msg`, or IDL when the text starts with `module`) and a CDR payload
/// (see [`split_decoder_input`]).
pub fn cdr_decode(data: &[u8]) {
    decode_with(data, Dialect::Ros2, Encoding::Cdr);
}

/// `.msg` text, with `MSG:` sections, in both dialects; what parses is compiled and rendered.
pub fn msg(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    for (dialect, root) in [
        (Dialect::Ros1, "fuzz/Root"),
        (Dialect::Ros2, "fuzz/msg/Root"),
    ] {
        let Some(root) = TypeName::parse(root) else {
            continue;
        };
        let Ok(defs) = parse_definition(&root, &text, DefinitionFormat::Msg, dialect) else {
            continue;
        };
        compile_and_render(&root, &defs, dialect);
    }
    // As a service text (rosbag2 stores `.srv` text for service event topics).
    if let Some(root) = TypeName::parse("fuzz/srv/Root_Event") {
        if let Ok(defs) = parse_definition(&root, &text, DefinitionFormat::Msg, Dialect::Ros2) {
            compile_and_render(&root, &defs, Dialect::Ros2);
        }
    }
}

/// OMG IDL text (`IDL:` sections), root `fuzz/msg/Root`; what parses is compiled and rendered.
pub fn idl(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let Some(root) = TypeName::parse("fuzz/msg/Root") else {
        return;
    };
    if let Ok(defs) = parse_definition(&root, &text, DefinitionFormat::Idl, Dialect::Ros2) {
        compile_and_render(&root, &defs, Dialect::Ros2);
    }
}

fn compile_and_render(root: &TypeName, defs: &[crate::msgdef::MsgDef], dialect: Dialect) {
    let Ok(schema) = Schema::compile(root, defs, registry(), dialect) else {
        return;
    };
    let _ = schema.shape();
    match dialect {
        Dialect::Ros1 => {
            let _ = crate::msgdef::ros1_message_definition(&schema);
            let _ = crate::msgdef::ros1_md5(&schema);
        }
        Dialect::Ros2 => {
            let _ = crate::msgdef::ros2_message_definition(&schema);
        }
    }
}
