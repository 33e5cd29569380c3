//! Every recording in ../shared/corpus/real (written by the ROS1 rosbag tool, rosbag2 and
//! others) is read, and every message agrees with rosbags wherever rosbags can read it.

use irispath_e2e::{compare, corpus, our_dump, rosbags_dump, try_rosbags_dump};
use std::path::PathBuf;

fn check(rel: &[&str], min_equal: usize) {
    let paths: Vec<PathBuf> = rel.iter().map(|r| corpus().join(r)).collect();
    let ours = our_dump(&paths);
    let theirs = rosbags_dump(&paths);
    let a = compare(&ours, &theirs);
    assert!(a.problems.is_empty(), "{rel:?}: {:#?}", a.problems);
    assert!(
        a.equal >= min_equal,
        "{rel:?}: only {} messages compared equal ({a:?})",
        a.equal
    );
}

#[test]
fn rosbag_js_uncompressed_bz2_lz4_unsorted() {
    check(&["rosbag.js/example.bag"], 8647);
    check(&["rosbag.js/example-bz2.bag"], 8647);
    check(&["rosbag.js/example-lz4.bag"], 8647);
    check(&["rosbag.js/example-unsorted-chunks.bag"], 3);
    check(&["rosbag.js/no-messages.bag"], 0);
}

#[test]
fn embag_pointclouds_arrays_and_old_bags() {
    check(&["embag/test/test.bag"], 15);
    check(&["embag/test/array_test.bag"], 20);
    check(&["embag/test/test_2.bag"], 2);
    check(&["embag/test/test_old_50779e4.bag"], 3454);
}

#[test]
fn fiducials_custom_types_and_compressed_images() {
    check(&["fiducials/aruco_detect/test/aruco_marker.bag"], 2);
    check(&["fiducials/fiducial_slam/test/aruco_images.bag"], 16);
    check(&["fiducials/fiducial_slam/test/aruco_transforms.bag"], 2);
    check(&["fiducials/fiducial_slam/test/fiducial_board_611.bag"], 33);
}

#[test]
fn rosbag2_sqlite_folders() {
    check(&["rosbag2/multiple_files"], 3177);
    check(&["rosbag2/sqlite3_wbag"], 6074);
    check(&["rosbag2/message_compression"], 1127);
    check(&["rosbag2/file_compression"], 775);
    check(&["rosbag2/sqlite3_bag_with_topics_and_service_events"], 2);
}

#[test]
fn rosbag2_mcap_folders_and_bare_mcaps() {
    check(&["rosbag2/mcap_wbag"], 6074);
    check(&["rosbag2/versioned_empty/only_topics.mcap"], 7);
    // rosbags decodes none of the service events here; irispath decodes all of them.
    check(&["rosbag2/versioned_empty/only_services.mcap"], 0);
    check(&["rosbag2/versioned_empty/topics_and_services.mcap"], 7);
    for f in [
        "only_services.mcap",
        "topics_and_services.mcap",
        "topics_and_services.db3",
    ] {
        let ours = our_dump(&[corpus().join("rosbag2/versioned_empty").join(f)]);
        assert!(ours.iter().all(|d| d.msg.is_ok()), "{f}: {ours:?}");
        let events = ours
            .iter()
            .filter(|d| d.topic == "/add_two_ints/_service_event")
            .count();
        assert_eq!(
            events,
            if f == "only_services.mcap" { 12 } else { 6 },
            "{f}"
        );
    }
}

/// rosbags (0.11.9) delivers no message of the two talker bags (it lists 20 but iterates
/// none), so only irispath's side can be checked: every record read, /topic decoded.
#[test]
fn talker_bags_that_rosbags_does_not_iterate() {
    for bag in ["rosbag2/mcap_talker", "rosbag2/sqlite3_talker"] {
        let ours = our_dump(&[corpus().join(bag)]);
        assert!(
            rosbags_dump(&[corpus().join(bag)]).is_empty(),
            "rosbags now reads {bag}: compare it"
        );
        assert_eq!(ours.len(), 20, "{bag}");
        let topic: Vec<_> = ours.iter().filter(|d| d.topic == "/topic").collect();
        assert_eq!(topic.len(), 10);
        assert_eq!(
            topic[0]
                .msg
                .as_ref()
                .map(|m| m["data"].as_str().map(str::to_string)),
            Ok(Some("Hello, world! 0".into()))
        );
    }
    // The sqlite3 talker carries a deliberately wrong definition of rcl_interfaces/msg/Log
    // (`uint8 level`): irispath trusts the file and reports the mismatch.
    let ours = our_dump(&[corpus().join("rosbag2/sqlite3_talker")]);
    let rosout: Vec<_> = ours.iter().filter(|d| d.topic == "/rosout").collect();
    assert!(
        rosout.iter().all(|d| d
            .msg
            .as_ref()
            .is_err_and(|e| e.contains("definition does not match"))),
        "{rosout:?}"
    );
}

/// Service events (`pkg/srv/Name_Event`, stored with the `.srv` text as definition): rosbags
/// 0.11.9 cannot parse that definition (the mcap bag does not open, the db3 events fail), so
/// irispath's events are checked for equality between the two storages rosbag2 wrote of the
/// same session, and the plain topics against rosbags.
#[test]
fn service_events_in_mcap_and_db3() {
    let mcap = corpus().join("rosbag2/mcap_bag_with_topics_and_service_events");
    let db3 = corpus().join("rosbag2/sqlite3_bag_with_topics_and_service_events");
    assert!(
        try_rosbags_dump(std::slice::from_ref(&mcap)).is_err(),
        "rosbags now opens the service-event mcap: compare it"
    );
    let events = |p: &PathBuf| -> Vec<serde_json::Value> {
        our_dump(std::slice::from_ref(p))
            .into_iter()
            .filter(|d| d.topic.ends_with("_service_event"))
            .map(|d| d.msg.unwrap_or_else(|e| panic!("{p:?}: {e}")))
            .collect()
    };
    let (a, b) = (events(&mcap), events(&db3));
    assert_eq!(a.len(), 8);
    assert_eq!(b.len(), 8);
    let strip = |v: &serde_json::Value| {
        let mut v = v.clone();
        v["info"]["stamp"] = serde_json::Value::Null;
        v["info"]["client_gid"] = serde_json::Value::Null;
        v
    };
    // The two sessions interleave the two services differently: compare as sorted sets.
    let mut sa: Vec<String> = a.iter().map(|v| strip(v).to_string()).collect();
    let mut sb: Vec<String> = b.iter().map(|v| strip(v).to_string()).collect();
    sa.sort();
    sb.sort();
    assert_eq!(sa, sb);
    let request = a
        .iter()
        .find(|e| e["request"].as_array().is_some_and(|r| !r.is_empty()))
        .expect("a request event");
    assert!(
        request["request"][0].get("float64_value").is_some(),
        "{request}"
    );
    check(&["rosbag2/sqlite3_bag_with_topics_and_service_events"], 2);
}

/// Several ROS1 bags are one run, merged in record-time order.
#[test]
fn split_ros1_bags_merge_in_time_order() {
    let paths = vec![
        corpus().join("rosbag.js/example.bag"),
        corpus().join("rosbag.js/example-unsorted-chunks.bag"),
    ];
    let ours = our_dump(&paths);
    assert_eq!(ours.len(), 8647 + 3);
    assert!(
        ours.windows(2)
            .all(|w| w[0].log_time_ns <= w[1].log_time_ns),
        "not in time order"
    );
    let a = compare(&ours, &rosbags_dump(&paths));
    assert!(a.problems.is_empty(), "{:#?}", a.problems);
}
