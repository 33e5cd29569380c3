//! rosbags reads what `irispath synth` writes, in all six formats, with the same values, and
//! synthetic runs are deterministic.

use irispath_e2e::{compare, our_dump, rosbags_dump};
use irispath_ingest::writer::OutputFormat;
use irispath_synth::recording::{write_recording, RecordingOptions};
use irispath_synth::{Scenario, SynthConfig};
use std::path::{Path, PathBuf};

fn synth(dir: &Path, format: OutputFormat, rgb_jpeg: bool) -> PathBuf {
    let scenario = Scenario::new(&SynthConfig::new(0.6, false, (128, 96))).expect("scenario");
    let name = match format {
        OutputFormat::Ros2Db3 | OutputFormat::Ros2Mcap => format.name().to_string(),
        OutputFormat::Mcap => "run.mcap".into(),
        _ => format!(
            "{}{}.bag",
            format.name(),
            if rgb_jpeg { "-jpeg" } else { "" }
        ),
    };
    let out = dir.join(name);
    write_recording(
        &scenario,
        &out,
        &RecordingOptions { format, rgb_jpeg },
        &|_, _| {},
    )
    .expect("written")
    .recording
}

#[test]
fn rosbags_reads_synth_output_in_every_format() {
    let dir = tempfile::tempdir().expect("tmp");
    for format in OutputFormat::ALL {
        let path = synth(dir.path(), format, false);
        let ours = our_dump(std::slice::from_ref(&path));
        let theirs = rosbags_dump(std::slice::from_ref(&path));
        let a = compare(&ours, &theirs);
        assert!(
            a.problems.is_empty(),
            "{}: {:#?}",
            format.name(),
            a.problems
        );
        assert_eq!(a.peer_failed, 0, "{}", format.name());
        assert!(
            a.topics_unread_by_peer.is_empty(),
            "{}: {:?}",
            format.name(),
            a.topics_unread_by_peer
        );
        assert_eq!(a.equal, ours.len(), "{}", format.name());
        assert!(
            ours.iter().any(|d| d.topic == "/livox/lidar"),
            "the Livox CustomMsg topic is there"
        );
    }
}

#[test]
fn jpeg_rgb_variant_reads_in_rosbags() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = synth(dir.path(), OutputFormat::Ros1Lz4, true);
    let ours = our_dump(std::slice::from_ref(&path));
    let a = compare(&ours, &rosbags_dump(std::slice::from_ref(&path)));
    assert!(a.problems.is_empty(), "{:#?}", a.problems);
    let jpeg = ours
        .iter()
        .find(|d| d.topic == "/camera/rgb/image_raw/compressed")
        .expect("compressed topic");
    assert_eq!(jpeg.msg.as_ref().expect("decoded")["format"], "jpeg");
}

#[test]
fn synth_is_deterministic() {
    let a = tempfile::tempdir().expect("tmp");
    let b = tempfile::tempdir().expect("tmp");
    for format in [
        OutputFormat::Ros1Bz2,
        OutputFormat::Ros2Db3,
        OutputFormat::Mcap,
    ] {
        let pa = synth(a.path(), format, false);
        let pb = synth(b.path(), format, false);
        let files = |p: &Path| -> Vec<(String, Vec<u8>)> {
            let mut out = Vec::new();
            if p.is_dir() {
                let mut names: Vec<_> = std::fs::read_dir(p)
                    .expect("dir")
                    .map(|e| e.expect("entry").path())
                    .collect();
                names.sort();
                for n in names {
                    out.push((
                        n.file_name()
                            .unwrap_or_default()
                            .to_string_lossy()
                            .into_owned(),
                        std::fs::read(&n).expect("read"),
                    ));
                }
            } else {
                out.push((String::new(), std::fs::read(p).expect("read")));
            }
            out
        };
        assert!(
            files(&pa) == files(&pb),
            "{}: two runs differ",
            format.name()
        );
        let ta = std::fs::read(irispath_synth::recording::truth_path(&pa)).expect("truth");
        let tb = std::fs::read(irispath_synth::recording::truth_path(&pb)).expect("truth");
        assert!(ta == tb, "truth differs");
    }
}
