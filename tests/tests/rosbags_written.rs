//! Files written by the Python `rosbags` library, in all six formats, decode in irispath to
//! the values rosbags itself decodes (every field, every message).

use irispath_e2e::{compare, our_dump, peer, rosbags_dump};
use std::path::PathBuf;

#[test]
fn six_formats_written_by_rosbags() {
    let dir = tempfile::tempdir().expect("tmp");
    peer("rosbags_write.py", &[dir.path().as_os_str()]);
    let cases: Vec<(&str, PathBuf)> = vec![
        ("ros1", dir.path().join("ros1.bag")),
        ("ros1-bz2", dir.path().join("ros1-bz2.bag")),
        ("ros1-lz4", dir.path().join("ros1-lz4.bag")),
        ("ros2-db3", dir.path().join("ros2-db3")),
        ("ros2-mcap", dir.path().join("ros2-mcap")),
        ("mcap", dir.path().join("ros2-mcap/ros2-mcap.mcap")),
    ];
    for (name, path) in cases {
        let ours = our_dump(std::slice::from_ref(&path));
        let theirs = rosbags_dump(std::slice::from_ref(&path));
        let a = compare(&ours, &theirs);
        assert!(a.problems.is_empty(), "{name}: {:#?}", a.problems);
        assert_eq!(a.peer_failed, 0, "{name}");
        assert_eq!(a.equal, 60, "{name}: every message of the five topics");
        // The custom type exercises alignment: its nested arrays must come through intact.
        let custom: Vec<_> = ours.iter().filter(|d| d.topic == "/custom").collect();
        let last = custom[11].msg.as_ref().expect("decoded");
        assert_eq!(last["inners"].as_array().map(Vec::len), Some(3), "{name}");
        assert_eq!(last["u64"].as_u64(), Some((1u64 << 63) + 11), "{name}");
    }
}

/// MCAP variants rosbags cannot write itself (written with the mcap library, serialised by
/// rosbags): ros2idl schemas, big-endian CDR, ROS1 encoding with ros1msg schemas.
#[test]
fn idl_schemas_big_endian_cdr_and_ros1_mcap() {
    let dir = tempfile::tempdir().expect("tmp");
    peer("rosbags_write.py", &[dir.path().as_os_str()]);
    for (name, messages) in [("idl.mcap", 6), ("big-endian.mcap", 60), ("ros1.mcap", 60)] {
        let path = dir.path().join(name);
        let ours = our_dump(std::slice::from_ref(&path));
        let a = compare(&ours, &rosbags_dump(std::slice::from_ref(&path)));
        assert!(a.problems.is_empty(), "{name}: {:#?}", a.problems);
        assert_eq!(a.peer_failed, 0, "{name}");
        assert_eq!(a.equal, messages, "{name}");
    }
}
