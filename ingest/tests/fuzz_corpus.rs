//! Replays the committed fuzz corpora (`fuzz/corpus/<target>/`) on stable: every file goes
//! through the same library function the libFuzzer target calls, so an input that once
//! crashed stays fixed. Seconds, not a fuzzing run.
//!
//! `write_seeds` (ignored) regenerates the seed files the corpora started from (see
//! fuzz/README.md): `cargo test -p irispath-ingest --test fuzz_corpus -- --ignored write_seeds`.

mod common;

use common::{image_msg, schema, string_msg};
use irispath_ingest::bag1::{Bag1Compression, Bag1Writer};
use irispath_ingest::codec::{encode, Encoding};
use irispath_ingest::fuzzing;
use irispath_ingest::mcapfile::{McapCompression, McapWriter};
use irispath_ingest::msgdef::Dialect;
use irispath_ingest::{OpenOptions, Recording};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[test]
fn every_fuzz_corpus_replays_without_panic() {
    for target in fuzzing::TARGETS {
        for f in fuzzing::corpus_files(target).unwrap_or_else(|e| panic!("{e}")) {
            let data = std::fs::read(&f).expect("read");
            match std::panic::catch_unwind(|| fuzzing::run(target, &data)) {
                Ok(known) => assert!(known, "unknown target {target}"),
                Err(_) => panic!("{target}: {} panics", f.display()),
            }
        }
    }
    // The files were written to a scratch folder of this process: none is left behind.
    let scratch = format!("irispath-fuzz-{}", std::process::id());
    for base in [PathBuf::from("/dev/shm"), std::env::temp_dir()] {
        let left = base.join(&scratch);
        assert!(!left.exists(), "{} was left behind", left.display());
    }
}

// ---- seeds -------------------------------------------------------------------------------

/// Seed files are at most this big.
const SEED_MAX: usize = 64 * 1024;

fn real() -> PathBuf {
    std::env::var_os("IRISPATH_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus/real"))
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

struct Seeds {
    root: PathBuf,
}

impl Seeds {
    fn put(&self, target: &str, name: &str, bytes: &[u8]) {
        if bytes.len() > SEED_MAX {
            return;
        }
        let dir = self.root.join(target);
        std::fs::create_dir_all(&dir).expect("mkdir");
        let name: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        std::fs::write(dir.join(format!("seed-{name}")), bytes).expect("write seed");
    }

    /// A container seed, plus decoder and definition seeds from its first message of each
    /// connection.
    fn recording(&self, target: &str, name: &str, bytes: &[u8], prefix: &[u8], path: &Path) {
        let mut seed = prefix.to_vec();
        seed.extend_from_slice(bytes);
        self.put(target, name, &seed);
        self.messages_of(name, path);
    }

    fn messages_of(&self, name: &str, path: &Path) {
        let Ok(rec) = Recording::open(&[path.to_path_buf()], &OpenOptions::default()) else {
            return;
        };
        let mut done = std::collections::BTreeSet::new();
        for m in rec.messages(None) {
            let Ok(m) = m else { break };
            if !done.insert(m.conn_index) {
                continue;
            }
            let info = &m.connection.info;
            let target = match info.encoding {
                Encoding::Ros1 => "ros1_decode",
                Encoding::Cdr => "cdr_decode",
            };
            let tag = format!("{name}-{}", info.topic);
            // The bundled definition by name, and the carried text as the root's definition.
            let mut named = format!("@{}\n", info.type_name).into_bytes();
            named.push(0);
            named.extend_from_slice(&m.data);
            self.put(target, &format!("{tag}-named"), &named);
            if let Some((text, format)) = &info.definition {
                let mut carried = text.clone().into_bytes();
                carried.push(0);
                carried.extend_from_slice(&m.data);
                self.put(target, &format!("{tag}-carried"), &carried);
                let def_target = match format {
                    irispath_ingest::msgdef::DefinitionFormat::Msg => "msg",
                    irispath_ingest::msgdef::DefinitionFormat::Idl => "idl",
                };
                self.put(def_target, &tag, text.as_bytes());
            }
        }
    }
}

fn small_bag(dir: &Path, compression: Bag1Compression) -> PathBuf {
    let path = dir.join(format!("small-{compression:?}.bag"));
    let mut w = Bag1Writer::create(&path, compression)
        .expect("create")
        .with_chunk_bytes(512);
    let s = schema("std_msgs/String", Dialect::Ros1);
    let img = schema("sensor_msgs/Image", Dialect::Ros1);
    let c = w.add_connection("/chatter", &s, "/test", false);
    let m = w.add_connection("/image", &img, "/test", false);
    for i in 0..12 {
        let t = 1_000_000_000 + i as u64 * 10_000_000;
        let a = encode(&s, &string_msg(i), Encoding::Ros1).expect("enc");
        w.write(c, t, &a).expect("write");
        let b = encode(
            &img,
            &image_msg(i as u32, Dialect::Ros1, 4, 3),
            Encoding::Ros1,
        )
        .expect("enc");
        w.write(m, t + 1, &b).expect("write");
    }
    w.finish().expect("finish")
}

fn small_mcap(dir: &Path, compression: McapCompression) -> PathBuf {
    let path = dir.join(format!("small-{compression:?}.mcap"));
    let mut w = McapWriter::create(&path, Encoding::Cdr, compression).expect("create");
    let s = schema("std_msgs/msg/String", Dialect::Ros2);
    let img = schema("sensor_msgs/msg/Image", Dialect::Ros2);
    let c = w
        .add_channel("/chatter", &s, &BTreeMap::new())
        .expect("channel");
    let m = w
        .add_channel("/image", &img, &BTreeMap::new())
        .expect("channel");
    for i in 0..12 {
        let t = 1_000_000_000 + i as u64 * 10_000_000;
        let a = encode(&s, &string_msg(i), Encoding::Cdr).expect("enc");
        w.write(c, t, &a).expect("write");
        let b = encode(
            &img,
            &image_msg(i as u32, Dialect::Ros2, 4, 3),
            Encoding::Cdr,
        )
        .expect("enc");
        w.write(m, t + 1, &b).expect("write");
    }
    w.finish().expect("finish")
}

fn small_db3(dir: &Path) -> PathBuf {
    let bag = dir.join("r2");
    let mut w = irispath_ingest::writer::RecordingWriter::create(
        &bag,
        irispath_ingest::writer::OutputFormat::Ros2Db3,
    )
    .expect("create");
    let t = w
        .add_topic(
            "/chatter",
            &irispath_ingest::msgdef::TypeName::parse("std_msgs/msg/String").expect("n"),
            false,
        )
        .expect("topic");
    for i in 0..20 {
        w.write(&t, 1_000 + i, &string_msg(i as usize))
            .expect("write");
    }
    w.finish().expect("finish");
    bag
}

fn find(hay: &[u8], needle: &[u8], from: usize) -> Option<usize> {
    hay.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| p + from)
}

/// The damages of tests/damaged.rs, applied to a small bag.
fn damaged_bags(seeds: &Seeds, dir: &Path) {
    let plain = std::fs::read(small_bag(dir, Bag1Compression::None)).expect("read");
    let lz4 = std::fs::read(small_bag(dir, Bag1Compression::Lz4)).expect("read");
    let bz2 = std::fs::read(small_bag(dir, Bag1Compression::Bz2)).expect("read");
    seeds.put("bag1", "damaged-truncated", &plain[..plain.len() * 6 / 10]);
    if let Some(i) = find(&lz4, b"index_pos=", 0) {
        let i = i + "index_pos=".len();
        let pos = u64::from_le_bytes(lz4[i..i + 8].try_into().expect("8")) as usize;
        let mut b = lz4.clone();
        b[i..i + 8].copy_from_slice(&0u64.to_le_bytes());
        b.truncate(pos);
        seeds.put("bag1", "damaged-killed", &b);
    }
    if let Some(c) = find(&bz2, b"compression=bz2", 0) {
        if let Some(d) = find(&bz2, b"BZh", c) {
            let mut b = bz2.clone();
            if d + 60 < b.len() {
                b[d + 60] ^= 0x5a;
            }
            seeds.put("bag1", "damaged-flipped-bz2", &b);
        }
    }
    if let Some(c) = find(&lz4, b"compression=lz4", 0) {
        if let Some(f) = find(&lz4, &[0x04, 0x22, 0x4d, 0x18], c) {
            let mut b = lz4.clone();
            let end = (f + 40).min(b.len());
            b[f + 10..end].fill(0xff);
            seeds.put("bag1", "damaged-bad-lz4", &b);
        }
        if let Some(s) = find(&lz4, b"size=", c) {
            let mut b = lz4.clone();
            b[s + 5..s + 9].copy_from_slice(&u32::MAX.to_le_bytes());
            seeds.put("bag1", "damaged-absurd-size", &b);
        }
    }
    let mut v12 = plain.clone();
    v12[..13].copy_from_slice(b"#ROSBAG V1.2\n");
    seeds.put("bag1", "damaged-v12", &v12);
    let mut junk = plain.clone();
    junk[..8].copy_from_slice(b"NOTABAG!");
    seeds.put("bag1", "damaged-junk", &junk);
    seeds.put("bag1", "damaged-empty", &[]);
    if let Some(c) = find(&plain, b"compression=none", 0) {
        if let Some(s) = find(&plain, b"size=", c) {
            let d = s + 5 + 4 + 4;
            let mut b = plain.clone();
            b[d..d + 4].copy_from_slice(&u32::MAX.to_le_bytes());
            seeds.put("bag1", "damaged-absurd-header", &b);
        }
    }
    if let Some(s) = find(&plain, &[b'r', b'g', b'b', b'8', 0, 12, 0, 0, 0], 0) {
        let s = s + 9;
        let mut b = plain.clone();
        b[s..s + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        seeds.put("bag1", "damaged-absurd-array", &b);
    }
}

fn damaged_mcaps(seeds: &Seeds, dir: &Path) {
    let z = std::fs::read(small_mcap(dir, McapCompression::Zstd)).expect("read");
    if let Some(f) = find(&z, &[0x28, 0xb5, 0x2f, 0xfd], 8) {
        let mut b = z.clone();
        if f + 30 < b.len() {
            b[f + 30] ^= 0x01;
        }
        seeds.put("mcap", "damaged-flipped", &b);
    }
    seeds.put("mcap", "damaged-cut", &z[..z.len() / 2]);
    let mut bad = z.clone();
    bad[..4].copy_from_slice(b"\x89XXX");
    seeds.put("mcap", "damaged-badmagic", &bad);
    let footer = z.len() - 8 - 29;
    if z[footer] == 0x02 {
        let summary = u64::from_le_bytes(z[footer + 9..footer + 17].try_into().expect("8"));
        let summary = summary as usize;
        if summary + 20 < z.len() {
            let mut b = z.clone();
            b[summary + 20] ^= 0x10;
            seeds.put("mcap", "damaged-summary-crc", &b);
        }
        if summary >= 13 && z[summary - 13] == 0x0f {
            let mut b = z.clone();
            b[summary - 13 + 9] ^= 0x01;
            seeds.put("mcap", "damaged-data-end-crc", &b);
        }
    }
}

const IDL_SEED: &str = r#"// generated from rosidl_adapter/resource/msg.idl.em
#include "builtin_interfaces/msg/Time.idl"

module fuzz {
  module msg {
    typedef double double__9[9];
    module Root_Constants {
      const uint8 A = 7;
      const string S = "s";
    };
    @verbatim (language="comment", text=
      "A root" "\n"
      "for fuzzing.")
    struct Root {
      builtin_interfaces::msg::Time stamp;
      string frame_id;
      double__9 k;
      sequence<uint8> data;
      sequence<int32, 4> small;
      string<8> name;
      wstring wide;
      unsigned long long big;
      float f[3];
      boolean flag;
      octet o;
      char c;
      int8 i8;
      uint16 u16;
      long l;
      short s;
    };
  };
};
================================================================================
IDL: builtin_interfaces/msg/Time
module builtin_interfaces {
  module msg {
    struct Time {
      @default (value=0)
      int32 sec;
      uint32 nanosec;
    };
  };
};
"#;

/// Writes the seed files of every target under fuzz/corpus (or `FUZZ_SEEDS_OUT`).
#[test]
#[ignore = "writes seed files; run by hand (fuzz/README.md)"]
fn write_seeds() {
    let root = std::env::var_os("FUZZ_SEEDS_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus"));
    let seeds = Seeds { root };
    let tmp = tempfile::tempdir().expect("tmp");
    let dir = tmp.path();

    // Files other tools wrote.
    let mut files = Vec::new();
    walk(&real(), &mut files);
    assert!(!files.is_empty(), "no real corpus at {}", real().display());
    for f in &files {
        let rel = f.strip_prefix(real()).unwrap_or(f).to_string_lossy();
        let bytes = std::fs::read(f).expect("read");
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default();
        if name == "metadata.yaml" {
            seeds.put("metadata", &rel, &bytes);
        } else if name.ends_with(".bag") {
            seeds.recording("bag1", &rel, &bytes, &[], f);
            if bytes.len() > SEED_MAX {
                seeds.put("bag1", &format!("{rel}-cut"), &bytes[..SEED_MAX]);
            }
        } else if name.ends_with(".mcap") {
            seeds.recording("mcap", &rel, &bytes, &[], f);
        } else if name.ends_with(".db3.zstd") {
            seeds.put("db3", &rel, &[&[2u8][..], &bytes].concat());
        } else if name.ends_with(".db3") {
            let mode = u8::from(rel.contains("message_compression"));
            seeds.recording("db3", &rel, &bytes, &[mode], f);
        }
        // Whole folders (with their metadata.yaml) give the decoder seeds of compressed bags.
        if name == "metadata.yaml" {
            if let Some(folder) = f.parent() {
                seeds.messages_of(&format!("{rel}-folder"), folder);
            }
        }
    }

    // Small files written by this crate, every compression.
    for c in [
        Bag1Compression::None,
        Bag1Compression::Bz2,
        Bag1Compression::Lz4,
    ] {
        let p = small_bag(dir, c);
        let bytes = std::fs::read(&p).expect("read");
        seeds.recording("bag1", &format!("written-{c:?}"), &bytes, &[], &p);
    }
    for c in [
        McapCompression::None,
        McapCompression::Zstd,
        McapCompression::Lz4,
    ] {
        let p = small_mcap(dir, c);
        let bytes = std::fs::read(&p).expect("read");
        seeds.recording("mcap", &format!("written-{c:?}"), &bytes, &[], &p);
    }
    let bag = small_db3(dir);
    let db = bag.join("r2_0.db3");
    let bytes = std::fs::read(&db).expect("read");
    seeds.recording("db3", "written", &bytes, &[0], &db);
    let yaml = std::fs::read(bag.join("metadata.yaml")).expect("read");
    seeds.put("metadata", "written", &yaml);

    // The damaged-input cases.
    damaged_bags(&seeds, dir);
    damaged_mcaps(&seeds, dir);

    // Definitions.
    let mut msgs = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("msgs"),
        &mut msgs,
    );
    for (i, p) in msgs
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "msg"))
        .enumerate()
    {
        if i % 4 == 0 {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default();
            seeds.put(
                "msg",
                &format!("bundled-{name}"),
                &std::fs::read(p).expect("read"),
            );
        }
    }
    seeds.put("idl", "rosidl", IDL_SEED.as_bytes());
    seeds.put(
        "cdr_decode",
        "idl-root",
        &[IDL_SEED.as_bytes(), &[0, 0, 1, 0, 0]].concat(),
    );
}
