//! The corpus of damaged inputs: each case builds a valid recording, damages it one way, and
//! asserts the exact error it must give (file, place, what was expected), that nothing
//! panics, and that no single allocation exceeds the file's size.

mod common;

use common::{image_msg, schema, string_msg};
use irispath_ingest::bag1::{Bag1Compression, Bag1Writer};
use irispath_ingest::codec::{decode, encode, Encoding};
use irispath_ingest::inspect::inspect;
use irispath_ingest::mcapfile::{McapCompression, McapWriter};
use irispath_ingest::msgdef::{
    parse_definition, DefinitionFormat, Dialect, Registry, Schema, TypeName,
};
use irispath_ingest::{OpenOptions, Recording};
use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Records the largest single allocation, so cases can assert it stays below the file size.
struct Largest;
static LARGEST: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Largest {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        LARGEST.fetch_max(n, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static ALLOC: Largest = Largest;
/// The allocator is process-wide: cases run one at a time so measurements do not mix.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

const MESSAGES: usize = 120;
/// libbz2's decoder state for 900 kB blocks (4 bytes per block byte).
const BZ2_WORKING_MEMORY: usize = 3_600_000;

/// A ROS1 bag with /chatter and /image, several chunks.
fn ros1_bag(dir: &Path, compression: Bag1Compression) -> PathBuf {
    let path = dir.join(format!("valid-{compression:?}.bag"));
    let mut w = Bag1Writer::create(&path, compression)
        .expect("create")
        .with_chunk_bytes(16 * 1024);
    let s = schema("std_msgs/String", Dialect::Ros1);
    let img = schema("sensor_msgs/Image", Dialect::Ros1);
    let c = w.add_connection("/chatter", &s, "/test", false);
    let m = w.add_connection("/image", &img, "/test", false);
    for i in 0..MESSAGES {
        let t = 1_000_000_000 + i as u64 * 10_000_000;
        w.write(
            c,
            t,
            &encode(&s, &string_msg(i), Encoding::Ros1).expect("enc"),
        )
        .expect("write");
        w.write(
            m,
            t + 1,
            &encode(
                &img,
                &image_msg(i as u32, Dialect::Ros1, 32, 24),
                Encoding::Ros1,
            )
            .expect("enc"),
        )
        .expect("write");
    }
    w.finish().expect("finish")
}

/// A plain MCAP file (zstd chunks, CDR).
fn mcap_file(dir: &Path) -> PathBuf {
    let path = dir.join("valid.mcap");
    let mut w = McapWriter::create(&path, Encoding::Cdr, McapCompression::Zstd).expect("create");
    let s = schema("std_msgs/msg/String", Dialect::Ros2);
    let img = schema("sensor_msgs/msg/Image", Dialect::Ros2);
    let c = w
        .add_channel("/chatter", &s, &BTreeMap::new())
        .expect("channel");
    let m = w
        .add_channel("/image", &img, &BTreeMap::new())
        .expect("channel");
    for i in 0..MESSAGES * 30 {
        let t = 1_000_000_000 + i as u64 * 10_000_000;
        w.write(
            c,
            t,
            &encode(&s, &string_msg(i), Encoding::Cdr).expect("enc"),
        )
        .expect("write");
        w.write(
            m,
            t + 1,
            &encode(
                &img,
                &image_msg(i as u32, Dialect::Ros2, 32, 24),
                Encoding::Cdr,
            )
            .expect("enc"),
        )
        .expect("write");
    }
    w.finish().expect("finish")
}

fn open(p: &Path, salvage: bool) -> Result<Recording, String> {
    Recording::open(
        &[p.to_path_buf()],
        &OpenOptions {
            salvage,
            msg_paths: Vec::new(),
        },
    )
    .map_err(|e| e.to_string())
}

/// Opens and verifies; the error (open or read) as text, or the report.
fn verify(p: &Path, salvage: bool) -> Result<irispath_ingest::inspect::InspectReport, String> {
    let rec = open(p, salvage)?;
    inspect(&rec, true).map_err(|e| e.to_string())
}

fn damaged(src: &Path, name: &str, f: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut bytes = std::fs::read(src).expect("read");
    f(&mut bytes);
    let out = src.with_file_name(name);
    std::fs::write(&out, bytes).expect("write");
    out
}

fn find(hay: &[u8], needle: &[u8], from: usize) -> usize {
    hay[from..]
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| p + from)
        .expect("pattern present")
}

/// Runs `f` and asserts no single allocation in it exceeded `limit` bytes.
fn bounded<T>(limit: usize, f: impl FnOnce() -> T) -> T {
    LARGEST.store(0, Ordering::Relaxed);
    let out = f();
    let largest = LARGEST.load(Ordering::Relaxed);
    assert!(
        largest <= limit,
        "an allocation of {largest} bytes, more than the file's {limit}"
    );
    out
}

fn assert_err(r: Result<impl std::fmt::Debug, String>, parts: &[&str]) -> String {
    let e = r.expect_err("the damage must be reported");
    for p in parts {
        assert!(e.contains(p), "error `{e}` lacks `{p}`");
    }
    e
}

#[test]
fn truncated_ros1_bag_names_the_place_and_salvage_keeps_intact_chunks() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::None);
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let cut = damaged(&valid, "truncated.bag", |b| b.truncate(len * 6 / 10));
    bounded(len, || {
        assert_err(
            verify(&cut, false),
            &["truncated.bag", "byte ", "the file ends inside a record"],
        )
    });
    let report = bounded(len, || verify(&cut, true)).expect("salvage reads what is intact");
    assert_eq!(report.lost.len(), 1, "{:?}", report.lost);
    assert!(
        report.message_count > 0 && report.message_count < 2 * MESSAGES as u64,
        "{}",
        report.message_count
    );
    assert_eq!(report.decode_errors(), 0);
}

#[test]
fn bag_without_index_is_read_by_scanning() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::Lz4);
    let bytes = std::fs::read(&valid).expect("read");
    let index = find(&bytes, b"index_pos=", 0) + "index_pos=".len();
    let index_pos =
        u64::from_le_bytes(bytes[index..index + 8].try_into().expect("8 bytes")) as usize;
    // A killed `rosbag record`: index position never written, index records never appended.
    let killed = damaged(&valid, "killed.bag", |b| {
        b[index..index + 8].copy_from_slice(&0u64.to_le_bytes());
        b.truncate(index_pos);
    });
    let report = verify(&killed, false).expect("scanned");
    assert_eq!(report.message_count, 2 * MESSAGES as u64);
    assert_eq!(report.decode_errors(), 0);
    assert!(
        report.files[0]
            .notes
            .iter()
            .any(|n| n.contains("indexed by scanning")),
        "{:?}",
        report.files[0].notes
    );
}

#[test]
fn flipped_byte_in_a_bz2_chunk() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::Bz2);
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    let chunk = find(&bytes, b"compression=bz2", 0);
    let data = find(&bytes, b"BZh", chunk);
    let bad = damaged(&valid, "flipped.bag", |b| b[data + 200] ^= 0x5a);
    // bzip2 needs 3.6 MB of working memory for a level-9 stream whatever the input; beyond
    // that nothing grows with the damage.
    bounded(len.max(BZ2_WORKING_MEMORY), || {
        assert_err(
            verify(&bad, false),
            &["flipped.bag", "chunk", "bz2", "topic /chatter, /image"],
        )
    });
    let report = verify(&bad, true).expect("salvage");
    assert_eq!(report.lost.len(), 1);
    assert!(
        report.lost_records > 0,
        "the chunk info says how many records the chunk held"
    );
    assert_eq!(
        report.message_count + report.lost_records,
        2 * MESSAGES as u64
    );
}

#[test]
fn bad_lz4_data_and_an_absurd_chunk_size() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::Lz4);
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    let chunk = find(&bytes, b"compression=lz4", 0);
    let frame = find(&bytes, &[0x04, 0x22, 0x4d, 0x18], chunk);
    let bad = damaged(&valid, "badlz4.bag", |b| {
        b[frame + 40..frame + 80].fill(0xff)
    });
    assert_err(verify(&bad, false), &["badlz4.bag", "chunk at byte", "lz4"]);
    let size = find(&bytes, b"size=", chunk) + 5;
    let absurd = damaged(&valid, "absurd-size.bag", |b| {
        b[size..size + 4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    // The claim of 4 GiB is never allocated: growth follows the real output.
    bounded(len.max(64 * 1024), || {
        assert_err(
            verify(&absurd, false),
            &["absurd-size.bag", "expands to 4294967295 bytes"],
        )
    });
}

#[test]
fn wrong_magic_and_empty_files() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::None);
    let old = damaged(&valid, "v12.bag", |b| {
        b[..13].copy_from_slice(b"#ROSBAG V1.2\n")
    });
    assert_err(verify(&old, false), &["v12.bag", "unsupported", "V1.2"]);
    let junk = damaged(&valid, "junk.bag", |b| b[..8].copy_from_slice(b"NOTABAG!"));
    assert_err(
        verify(&junk, false),
        &["junk.bag", "byte 0", "expected a recording"],
    );
    let empty = damaged(&valid, "empty.bag", |b| b.clear());
    assert_err(verify(&empty, false), &["empty.bag", "empty file"]);
    let mcap = mcap_file(dir.path());
    let bad = damaged(&mcap, "badmagic.mcap", |b| {
        b[..4].copy_from_slice(b"\x89XXX")
    });
    assert_err(verify(&bad, false), &["badmagic.mcap", "byte 0"]);
}

#[test]
fn absurd_record_header_length_inside_a_chunk() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::None);
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    let chunk = find(&bytes, b"compression=none", 0);
    // The first record inside the chunk data: its header length becomes 2^32 - 1.
    let data = find(&bytes, b"size=", chunk) + 5 + 4 + 4;
    let bad = damaged(&valid, "absurd-header.bag", |b| {
        b[data..data + 4].copy_from_slice(&u32::MAX.to_le_bytes())
    });
    bounded(len, || {
        assert_err(
            verify(&bad, false),
            &[
                "absurd-header.bag",
                "chunk at byte",
                "byte 0 of its data",
                "record header of 4294967295 bytes",
            ],
        )
    });
}

#[test]
fn definition_that_does_not_match_the_payload() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("mismatch.bag");
    let mut w = Bag1Writer::create(&path, Bag1Compression::None).expect("create");
    // Declared as std_msgs/Header-less Int64, written as String payloads.
    let int = schema("std_msgs/Int64", Dialect::Ros1);
    let s = schema("std_msgs/String", Dialect::Ros1);
    let c = w.add_connection("/chatter", &int, "/test", false);
    for i in 0..5 {
        w.write(
            c,
            1_000 + i,
            &encode(&s, &string_msg(i as usize), Encoding::Ros1).expect("enc"),
        )
        .expect("write");
    }
    w.finish().expect("finish");
    let report = verify(&path, false).expect("the file is intact");
    assert_eq!(report.decode_errors(), 5);
    let err = &report.topics[0].errors[0];
    assert!(
        err.contains("definition does not match the payload") && err.contains("chunk at byte"),
        "{err}"
    );
}

#[test]
fn absurd_array_length_is_rejected_before_allocating() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = ros1_bag(dir.path(), Bag1Compression::None);
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    // The image data length (u32 before 2304 pixel bytes): 96 = step, then the length.
    let step = find(&bytes, &[b'r', b'g', b'b', b'8', 0, 96, 0, 0, 0], 0) + 9;
    let bad = damaged(&valid, "absurd-array.bag", |b| {
        b[step..step + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes())
    });
    let report = bounded(len, || verify(&bad, false)).expect("structure intact");
    let image = report
        .topics
        .iter()
        .find(|t| t.topic == "/image")
        .expect("image topic");
    assert_eq!(image.decode_errors, Some(1));
    assert!(
        image.errors[0].contains("field data")
            && image.errors[0].contains("found a length of 4294967280"),
        "{}",
        image.errors[0]
    );
}

#[test]
fn mcap_flipped_chunk_byte_and_truncation() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = mcap_file(dir.path());
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    let zstd = find(&bytes, &[0x28, 0xb5, 0x2f, 0xfd], 8);
    let bad = damaged(&valid, "flipped.mcap", |b| b[zstd + 300] ^= 0x01);
    // Intact chunks legitimately decompress to up to the writer's 4 MiB chunk size.
    bounded(len.max(5 << 20), || {
        assert_err(verify(&bad, false), &["flipped.mcap", "chunk at byte"])
    });
    let cut = damaged(&valid, "cut.mcap", |b| b.truncate(len / 2));
    assert_err(verify(&cut, false), &["cut.mcap", "truncated?"]);
    let report = verify(&cut, true).expect("salvage");
    assert_eq!(report.lost.len(), 1);
    assert!(report.message_count > 0);
    assert_eq!(report.decode_errors(), 0);
}

#[test]
fn damaged_sqlite_file_names_the_file() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let bag = dir.path().join("r2");
    let mut w = irispath_ingest::writer::RecordingWriter::create(
        &bag,
        irispath_ingest::writer::OutputFormat::Ros2Db3,
    )
    .expect("create");
    let t = w
        .add_topic(
            "/chatter",
            &TypeName::parse("std_msgs/msg/String").expect("n"),
            false,
        )
        .expect("topic");
    for i in 0..500 {
        w.write(&t, 1_000 + i, &string_msg(i as usize))
            .expect("write");
    }
    w.finish().expect("finish");
    let db = bag.join("r2_0.db3");
    let len = std::fs::metadata(&db).expect("meta").len() as usize;
    // Overwrite the b-tree pages after the first (schema) page.
    let mut bytes = std::fs::read(&db).expect("read");
    bytes[4096..len]
        .iter_mut()
        .step_by(7)
        .for_each(|b| *b ^= 0xa5);
    std::fs::write(&db, bytes).expect("write");
    assert_err(verify(&bag, false), &["r2_0.db3", "sqlite3"]);
}

#[test]
fn mcap_summary_and_data_section_crcs_are_checked() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = mcap_file(dir.path());
    let report = verify(&valid, false).expect("valid");
    assert_eq!(report.problems(), 0);
    let bytes = std::fs::read(&valid).expect("read");
    // The footer (op 0x02, length 20) before the closing magic names the summary start.
    let footer = bytes.len() - 8 - 29;
    assert_eq!(bytes[footer], 0x02);
    let summary =
        u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().expect("8")) as usize;
    let bad = damaged(&valid, "summary.mcap", |b| b[summary + 20] ^= 0x10);
    let report = verify(&bad, false).expect("the data section is intact");
    assert_eq!(report.decode_errors(), 0);
    let errors = &report.files[0].integrity_errors;
    assert!(
        errors.len() == 1
            && errors[0].contains("summary section CRC")
            && errors[0].contains("summary.mcap"),
        "{errors:?}"
    );
    // The data-end record (op 0x0f) just before the summary holds the data section CRC.
    let data_end = summary - 13;
    assert_eq!(bytes[data_end], 0x0f);
    let bad = damaged(&valid, "dataend.mcap", |b| b[data_end + 9] ^= 0x01);
    let report = verify(&bad, false).expect("readable");
    assert!(
        report.files[0]
            .integrity_errors
            .iter()
            .any(|e| e.contains("data section CRC")),
        "{:?}",
        report.files[0].integrity_errors
    );
}

/// The first top-level record with this opcode in an MCAP file: its offset.
fn mcap_record(bytes: &[u8], opcode: u8) -> usize {
    let mut at = 8;
    while bytes[at] != opcode {
        at += 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().expect("8")) as usize;
    }
    at
}

/// Fuzzing (target mcap) found 16 inputs that made the reader allocate up to 4 GiB: the mcap
/// crate reserves a string's claimed length before reading it. The crash inputs are kept in
/// fuzz/corpus/mcap, the smallest also in tests/damaged/.
#[test]
fn mcap_absurd_string_length_in_a_record_is_refused_before_allocating() {
    let _serial = serial();
    let dir = tempfile::tempdir().expect("tmp");
    let valid = mcap_file(dir.path());
    let len = std::fs::metadata(&valid).expect("meta").len() as usize;
    let bytes = std::fs::read(&valid).expect("read");
    // A chunk body: three u64 and a u32, then the compression string's length.
    let chunk = mcap_record(&bytes, 0x06);
    let bad = damaged(&valid, "absurd-string.mcap", |b| {
        b[chunk + 9 + 28..chunk + 9 + 32].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes())
    });
    let e = bounded(len, || {
        assert_err(
            verify(&bad, false),
            &[
                "absurd-string.mcap",
                &format!("byte {chunk}: expected a chunk record header"),
                "found a length of 4294967280",
            ],
        )
    });
    assert!(
        e.contains("a string of at most") && e.contains("at byte 28 of the record (op 0x06)"),
        "{e}"
    );
    // A channel's topic (after its id and schema id).
    let channel = mcap_record(&bytes, 0x04);
    let bad = damaged(&valid, "absurd-topic.mcap", |b| {
        b[channel + 9 + 4..channel + 9 + 8].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes())
    });
    bounded(len, || {
        assert_err(
            verify(&bad, false),
            &[
                "absurd-topic.mcap",
                &format!("byte {channel}: expected a valid channel record"),
                "at byte 4 of the record (op 0x04), found a length of 4294967280",
            ],
        )
    });
    // The stored crash input: the library string of its header record.
    let input =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/damaged/mcap-oom-header-string.mcap");
    // Its header record claims a library string of 4 GiB: skipped (the header is optional),
    // the walk goes on to the damage after it.
    bounded(64 << 20, || {
        assert_err(
            verify(&input, false),
            &[
                "mcap-oom-header-string.mcap",
                "byte 923: expected a record (op 0x65) of 3611951168431746915 bytes, 1033 left",
            ],
        )
    });
}

fn compiled(root: &str, text: &str, d: Dialect) -> Schema {
    let root = TypeName::parse(root).expect("name");
    let defs = parse_definition(&root, text, DefinitionFormat::Msg, d).expect("parses");
    Schema::compile(&root, &defs, &Registry::bundled(), d).expect("compiles")
}

/// Found by review while writing the fuzz targets, confirmed with the msg target (overflow
/// panic in `ros1_fixed`): fixed arrays whose total size does not fit in 64 bits.
#[test]
fn fixed_array_sizes_beyond_the_address_space_are_no_fixed_size() {
    let text = "B[4294967295] b\n================\nMSG: fuzz/B\nuint64[4294967295] a\n";
    let s = compiled("fuzz/Root", text, Dialect::Ros1);
    assert_eq!(s.root().ros1_fixed_size, None);
    let e = decode(&s, &[], Encoding::Ros1).expect_err("no such payload");
    assert_eq!(
        e.to_string(),
        "field b: at payload byte 0: expected an array of at most 0 elements here, found a length of 4294967295"
    );
    let s = compiled("fuzz/msg/Root", text, Dialect::Ros2);
    assert_eq!(s.root().cdr_strides, [None; 8]);
}

/// Found by review, confirmed with the cdr_decode target (a timeout): the CDR layout of a
/// fixed array of structs was simulated element by element, 10^10 steps here.
#[test]
fn nested_fixed_arrays_of_structs_are_laid_out_without_walking_every_element() {
    let text = "B[100000] b\n================\nMSG: fuzz/B\nC[100000] c\n================\nMSG: fuzz/C\nuint8 x\n";
    let started = std::time::Instant::now();
    let s = compiled("fuzz/msg/Root", text, Dialect::Ros2);
    assert!(started.elapsed().as_secs() < 5, "{:?}", started.elapsed());
    assert_eq!(s.types[1].cdr_strides, [Some(100_000); 8]);
    // Padding that depends on the phase: {uint8, float64} is 16 bytes at phase 0.
    let text = "D[1001] d\n================\nMSG: fuzz/D\nA[3] x\n================\nMSG: fuzz/A\nuint8 a\nfloat64 b\n";
    let s = compiled("fuzz/msg/Root", text, Dialect::Ros2);
    let d = s.types.iter().find(|t| t.name.short() == "D").expect("D");
    assert_eq!(d.cdr_strides[0], Some(48));
    assert_eq!(s.root().cdr_strides[0], Some(48 * 1001));
}

/// Found by review, confirmed with the ros1_decode target (timeouts): nested fixed arrays of
/// an empty type made 10^12 elements from no bytes; all such elements of one message now
/// count against one bound.
#[test]
fn nested_arrays_of_empty_types_are_bounded_in_total() {
    let text = "B[1000000] b\n================\nMSG: fuzz/B\nC[1000000] c\n================\nMSG: fuzz/C\n";
    let s = compiled("fuzz/Root", text, Dialect::Ros1);
    let e = decode(&s, &[], Encoding::Ros1).expect_err("too many");
    assert_eq!(
        e.to_string(),
        "field b: at payload byte 0: expected at most 65536 elements of empty types in one message, found an array of 1000000 after 0"
    );
    // Inside an element that takes bytes: such a type is not packed, so the bound holds.
    let text = "B[1000] b\n================\nMSG: fuzz/B\nuint8 x\nC[1000000] c\n================\nMSG: fuzz/C\n";
    let s = compiled("fuzz/Root", text, Dialect::Ros1);
    assert_eq!(s.root().ros1_fixed_size, None);
    let e = decode(&s, &[0; 1000], Encoding::Ros1).expect_err("too many");
    assert_eq!(
        e.to_string(),
        "field b[0].c: at payload byte 1: expected at most 65536 elements of empty types in one message, found an array of 1000000 after 0"
    );
}

/// The libFuzzer timeout of `ros1_decode` (`fuzz/corpus/ros1_decode/crash-empty-type-arrays-slow`):
/// 1000 elements of 500 000 empty elements each stayed under the old bound of 2^20 for two
/// elements, a million empty values decoded (1.3 s in the fuzz build); the bound of 2^16 refuses
/// the first array.
#[test]
fn crash_empty_type_arrays_slow_is_refused_at_the_first_array() {
    let text = "B[1000] b\n================\nMSG: fuzz/B\nuint8 x\nC[0500000] c\n================\nMSG: fuzz/C\n";
    let s = compiled("fuzz/Root", text, Dialect::Ros1);
    let e = decode(&s, &[0; 1000], Encoding::Ros1).expect_err("too many");
    assert_eq!(
        e.to_string(),
        "field b[0].c: at payload byte 1: expected at most 65536 elements of empty types in one message, found an array of 500000 after 0"
    );
    // Below the bound, empty elements still decode.
    let text = "B[2] b\n================\nMSG: fuzz/B\nuint8 x\nC[30000] c\n================\nMSG: fuzz/C\n";
    let s = compiled("fuzz/Root", text, Dialect::Ros1);
    decode(&s, &[0; 2], Encoding::Ros1).expect("60000 empty elements decode");
}
