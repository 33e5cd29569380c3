//! Typed views over both ROS generations: values as written, and large arrays borrowed from
//! the payload (zero-copy).

mod common;

use common::schema;
use irispath_ingest::codec::{encode, Encoding, PrimSlice, Value};
use irispath_ingest::msgdef::Dialect;
use irispath_ingest::views::{
    view, CameraInfoView, ImageView, LivoxCustomView, OdometryView, PointCloud2View, TfMessageView,
};

fn enc(d: Dialect) -> Encoding {
    if d == Dialect::Ros1 {
        Encoding::Ros1
    } else {
        Encoding::Cdr
    }
}

fn header(d: Dialect, frame: &str) -> Value<'static> {
    match d {
        Dialect::Ros1 => Value::Struct(vec![
            Value::U32(7),
            Value::Time { sec: 12, nsec: 34 },
            Value::String(frame.to_string().into()),
        ]),
        Dialect::Ros2 => Value::Struct(vec![
            Value::Struct(vec![Value::I32(12), Value::U32(34)]),
            Value::String(frame.to_string().into()),
        ]),
    }
}

fn within(inner: &[u8], outer: &[u8]) -> bool {
    let (a, b) = (outer.as_ptr() as usize, inner.as_ptr() as usize);
    b >= a && b + inner.len() <= a + outer.len()
}

#[test]
fn image_and_camera_info_in_both_generations() {
    for d in [Dialect::Ros1, Dialect::Ros2] {
        let s = schema("sensor_msgs/Image", d);
        let pixels: Vec<u8> = (0..6 * 4 * 2).map(|i| i as u8).collect();
        let msg = Value::Struct(vec![
            header(d, "ir"),
            Value::U32(4),
            Value::U32(6),
            Value::String("mono16".into()),
            Value::U8(0),
            Value::U32(12),
            Value::Prims(PrimSlice::from_u8s(&pixels)),
        ]);
        let bytes = encode(&s, &msg, enc(d)).expect("encodes");
        let v: ImageView = view(&s, &bytes, enc(d)).expect("view");
        assert_eq!(
            (v.width, v.height, v.step, v.encoding.as_str()),
            (6, 4, 12, "mono16")
        );
        assert_eq!(v.header.stamp_ns, 12_000_000_034);
        assert_eq!(
            v.header.seq,
            if d == Dialect::Ros1 { Some(7) } else { None }
        );
        assert_eq!(v.data, &pixels[..]);
        assert!(
            within(v.data, &bytes),
            "pixels are borrowed from the payload"
        );
        assert_eq!(v.row(1), Some(&pixels[12..24]));

        let ci = schema("sensor_msgs/CameraInfo", d);
        let f = |v: &[f64]| Value::Prims(PrimSlice::from_f64s(v));
        let k: Vec<f64> = (0..9).map(f64::from).collect();
        let p: Vec<f64> = (0..12).map(|x| f64::from(x) * 0.5).collect();
        let roi = Value::Struct(vec![
            Value::U32(0),
            Value::U32(0),
            Value::U32(0),
            Value::U32(0),
            Value::Bool(false),
        ]);
        let msg = Value::Struct(vec![
            header(d, "ir"),
            Value::U32(4),
            Value::U32(6),
            Value::String("plumb_bob".into()),
            f(&[0.1, -0.2, 0.0, 0.0, 0.01]),
            f(&k),
            f(&k),
            f(&p),
            Value::U32(0),
            Value::U32(0),
            roi,
        ]);
        let bytes = encode(&ci, &msg, enc(d)).expect("encodes");
        let v: CameraInfoView = view(&ci, &bytes, enc(d)).expect("view");
        assert_eq!(v.d, vec![0.1, -0.2, 0.0, 0.0, 0.01]);
        assert_eq!(v.k[4], 4.0);
        assert_eq!(v.p[11], 5.5);
        // A view of the wrong type says what it expected.
        let err = view::<ImageView>(&ci, &bytes, enc(d)).expect_err("wrong type");
        assert!(
            err.to_string().contains("a sensor_msgs/Image message"),
            "{err}"
        );
    }
}

#[test]
fn pointcloud_fields_and_livox_points_zero_copy() {
    for d in [Dialect::Ros1, Dialect::Ros2] {
        let s = schema("sensor_msgs/PointCloud2", d);
        let field = |n: &str, o: u32| {
            Value::Struct(vec![
                Value::String(n.to_string().into()),
                Value::U32(o),
                Value::U8(7),
                Value::U32(1),
            ])
        };
        let mut data = Vec::new();
        for i in 0..5 {
            for v in [i as f32, -(i as f32), 0.5, 100.0 + i as f32] {
                data.extend_from_slice(&v.to_le_bytes());
            }
        }
        let msg = Value::Struct(vec![
            header(d, "velodyne"),
            Value::U32(1),
            Value::U32(5),
            Value::Array(vec![
                field("x", 0),
                field("y", 4),
                field("z", 8),
                field("intensity", 12),
            ]),
            Value::Bool(false),
            Value::U32(16),
            Value::U32(80),
            Value::Prims(PrimSlice::from_u8s(&data)),
            Value::Bool(true),
        ]);
        let bytes = encode(&s, &msg, enc(d)).expect("encodes");
        let v: PointCloud2View = view(&s, &bytes, enc(d)).expect("view");
        assert_eq!(v.len(), 5);
        assert_eq!(v.read_f64("y"), Some(vec![0.0, -1.0, -2.0, -3.0, -4.0]));
        assert_eq!(v.read_f64("intensity").map(|i| i[4]), Some(104.0));
        assert!(within(v.data, &bytes));

        let l = schema("livox_ros_driver2/CustomMsg", d);
        let pts: Vec<Value> = (0..300u32)
            .map(|i| {
                Value::Struct(vec![
                    Value::U32(i * 10),
                    Value::F32(i as f32),
                    Value::F32(1.5),
                    Value::F32(-2.0),
                    Value::U8((i % 256) as u8),
                    Value::U8(0),
                    Value::U8((i % 4) as u8),
                ])
            })
            .collect();
        let msg = Value::Struct(vec![
            header(d, "livox"),
            Value::U64(99),
            Value::U32(300),
            Value::U8(1),
            Value::Prims(PrimSlice::from_u8_vec(vec![0; 3])),
            Value::Array(pts),
        ]);
        let bytes = encode(&l, &msg, enc(d)).expect("encodes");
        let v: LivoxCustomView = view(&l, &bytes, enc(d)).expect("view");
        assert_eq!(v.len(), 300);
        let p = v.point(257).expect("point");
        assert_eq!(
            (p.offset_time, p.x, p.y, p.z, p.reflectivity, p.line),
            (2570, 257.0, 1.5, -2.0, 1, 1)
        );
        assert_eq!(
            v.points().map(|p| u64::from(p.offset_time)).sum::<u64>(),
            (0..300u64).map(|i| i * 10).sum::<u64>()
        );
    }
}

#[test]
fn odometry_and_tf_values() {
    for d in [Dialect::Ros1, Dialect::Ros2] {
        let s = schema("nav_msgs/Odometry", d);
        let v3 = |x: f64, y: f64, z: f64| {
            Value::Struct(vec![Value::F64(x), Value::F64(y), Value::F64(z)])
        };
        let q = Value::Struct(vec![
            Value::F64(0.0),
            Value::F64(0.0),
            Value::F64(0.6),
            Value::F64(0.8),
        ]);
        let cov: Vec<f64> = (0..36).map(f64::from).collect();
        let msg = Value::Struct(vec![
            header(d, "camera_init"),
            Value::String("body".into()),
            Value::Struct(vec![
                Value::Struct(vec![v3(1.0, 2.0, 3.0), q.clone()]),
                Value::Prims(PrimSlice::from_f64s(&cov)),
            ]),
            Value::Struct(vec![
                Value::Struct(vec![v3(0.5, 0.0, 0.0), v3(0.0, 0.0, 0.1)]),
                Value::Prims(PrimSlice::from_f64s(&cov)),
            ]),
        ]);
        let bytes = encode(&s, &msg, enc(d)).expect("encodes");
        let o: OdometryView = view(&s, &bytes, enc(d)).expect("view");
        assert_eq!(o.position, [1.0, 2.0, 3.0]);
        assert_eq!(o.orientation, [0.0, 0.0, 0.6, 0.8]);
        assert_eq!(o.child_frame_id, "body");
        assert_eq!(o.twist_covariance[35], 35.0);

        let tf = schema("tf2_msgs/TFMessage", d);
        let t = Value::Struct(vec![
            header(d, "base_link"),
            Value::String("velodyne".into()),
            Value::Struct(vec![v3(0.1, 0.0, 1.4), q]),
        ]);
        let bytes =
            encode(&tf, &Value::Struct(vec![Value::Array(vec![t])]), enc(d)).expect("encodes");
        let m: TfMessageView = view(&tf, &bytes, enc(d)).expect("view");
        assert_eq!(m.transforms[0].child_frame_id, "velodyne");
        assert_eq!(m.transforms[0].translation, [0.1, 0.0, 1.4]);
        assert_eq!(m.transforms[0].header.frame_id, "base_link");
    }
}
