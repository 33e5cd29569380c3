#!/usr/bin/env python3
"""Peer writer for the tests: writes the same messages with the `rosbags` library in the six
formats irispath reads (ROS1 bag uncompressed / bz2 / lz4, ROS2 bag folder sqlite3 / mcap, and
the plain .mcap file inside the latter), so the tests can compare what irispath decodes from
them with what rosbags decodes.

    rosbags_write.py OUT_DIR

Messages: standard sensor types with non-trivial values, and a custom type exercising every
primitive, fixed/bounded/dynamic arrays, strings and nested arrays (CDR alignment).
"""
import pathlib
import sys

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from peerlib import idl_sections
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

CUSTOM = """
bool flag
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
float32 f32
float64 f64
string text
float64[3] fixed
int16[] shorts
uint8[] raw
Inner[] inners
Inner single
string[] words
"""
INNER = """
uint8 tag
float64 value
string label
int32[2] pair
"""


def typestore(ros1):
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    types = {}
    types.update(get_types_from_msg(CUSTOM, 'irispath_test/msg/AllTypes'))
    types.update(get_types_from_msg(INNER, 'irispath_test/msg/Inner'))
    ts.register(types)
    return ts


def messages(ts, ros1):
    T = ts.types
    out = []
    for i in range(12):
        sec, nsec = 1_700_000_000 + i, 123_456_789 + i
        stamp = T['builtin_interfaces/msg/Time'](sec=sec, nanosec=nsec)
        header = (T['std_msgs/msg/Header'](seq=i, stamp=stamp, frame_id=f'frame_{i}')
                  if ros1 else T['std_msgs/msg/Header'](stamp=stamp, frame_id=f'frame_{i}'))
        t = (sec * 10**9 + nsec)
        img = T['sensor_msgs/msg/Image'](
            header=header, height=4, width=5, encoding='rgb8', is_bigendian=0, step=15,
            data=np.arange(60, dtype=np.uint8) + i)
        out.append(('/camera/rgb/image_raw', 'sensor_msgs/msg/Image', t, img))
        fields = [T['sensor_msgs/msg/PointField'](name=n, offset=o, datatype=7, count=1)
                  for n, o in (('x', 0), ('y', 4), ('z', 8), ('intensity', 12))]
        cloud = T['sensor_msgs/msg/PointCloud2'](
            header=header, height=1, width=3, fields=fields, is_bigendian=False, point_step=16,
            row_step=48, data=np.arange(48, dtype=np.uint8), is_dense=True)
        out.append(('/velodyne_points', 'sensor_msgs/msg/PointCloud2', t + 1, cloud))
        v3 = T['geometry_msgs/msg/Vector3']
        imu = T['sensor_msgs/msg/Imu'](
            header=header,
            orientation=T['geometry_msgs/msg/Quaternion'](x=0.1, y=-0.2, z=0.3, w=0.9),
            orientation_covariance=np.linspace(0, 1, 9),
            angular_velocity=v3(x=0.01 * i, y=-1.5, z=2.25),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=v3(x=0.0, y=0.1, z=9.81 + i),
            linear_acceleration_covariance=np.full(9, 1e-3))
        out.append(('/imu/data', 'sensor_msgs/msg/Imu', t + 2, imu))
        fix = T['sensor_msgs/msg/NavSatFix'](
            header=header, status=T['sensor_msgs/msg/NavSatStatus'](status=1, service=1),
            latitude=13.0181 + i * 1e-6, longitude=77.5672, altitude=920.5,
            position_covariance=np.arange(9, dtype=np.float64), position_covariance_type=2)
        out.append(('/gnss/fix', 'sensor_msgs/msg/NavSatFix', t + 3, fix))
        inner = T['irispath_test/msg/Inner']
        custom = T['irispath_test/msg/AllTypes'](
            flag=bool(i % 2), i8=-i, u8=200 + i, i16=-30000, u16=60000, i32=-(2**31) + i,
            u32=2**32 - 1 - i, i64=-(2**62), u64=2**63 + i, f32=1.5 + i, f64=-2.25e-10 * i,
            text='ünïcode ' * (i % 3), fixed=np.array([1.0, 2.0, 3.0 + i]),
            shorts=np.arange(i, dtype=np.int16) - 3, raw=np.arange(i % 5, dtype=np.uint8),
            inners=[inner(tag=k, value=k * 0.5, label='x' * k, pair=np.array([k, -k], dtype=np.int32))
                    for k in range(i % 4)],
            single=inner(tag=7, value=-1.0, label='one', pair=np.array([1, 2], dtype=np.int32)),
            words=['a', 'bb', ''][: i % 4])
        out.append(('/custom', 'irispath_test/msg/AllTypes', t + 4, custom))
    return out


def write_ros1(path, compression):
    ts = typestore(True)
    w = Writer1(path)
    if compression:
        w.set_compression(compression)
    with w:
        conns = {}
        for topic, typ, t, msg in messages(ts, True):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_ros1(msg, typ))


def write_ros2(path, plugin):
    ts = typestore(False)
    with Writer2(path, version=9, storage_plugin=plugin) as w:
        conns = {}
        for topic, typ, t, msg in messages(ts, False):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typ, typestore=ts)
            w.write(conns[topic], t, ts.serialize_cdr(msg, typ))


IDL = """// generated in the style of rosidl_adapter
module irispath_test {
  module msg {
    module Probe_Constants {
      const uint8 MODE_A = 1;
      const string NAME = "probe";
    };
    typedef double double__3[3];
    @verbatim (language="comment", text=
      "A probe of the IDL subset rosidl generates.")
    struct Probe {
      octet o;
      boolean b;
      int16 s;
      @default (value=7)
      uint64 big;
      double d;
      string text;
      string<8> short_text;
      sequence<float> floats;
      sequence<int32, 4> few;
      double__3 triple;
      irispath_test::msg::Leaf leaf;
      sequence<irispath_test::msg::Leaf> leaves;
    };
  };
};
================================================================================
IDL: irispath_test/msg/Leaf
module irispath_test {
  module msg {
    struct Leaf {
      uint8 k;
      double v;
    };
  };
};
"""


def write_mcap_variants(out):
    """Plain MCAP files rosbags cannot write itself: ros2idl schemas, big-endian CDR, and ROS1
    encoding with ros1msg schemas (written with the mcap library, serialised by rosbags)."""
    from mcap.writer import Writer as McapWriter
    from rosbags.typesys import get_types_from_idl

    ts = get_typestore(Stores.ROS2_HUMBLE)
    for section in reversed(idl_sections(IDL)):
        ts.register(get_types_from_idl(section))
    Probe, Leaf = ts.types['irispath_test/msg/Probe'], ts.types['irispath_test/msg/Leaf']
    with open(out / 'idl.mcap', 'wb') as f:
        w = McapWriter(f)
        w.start(profile='ros2', library='rosbags_write.py')
        sid = w.register_schema(name='irispath_test/msg/Probe', encoding='ros2idl', data=IDL.encode())
        cid = w.register_channel(topic='/probe', message_encoding='cdr', schema_id=sid)
        for i in range(6):
            msg = Probe(o=i, b=bool(i % 2), s=-i, big=2**40 + i, d=i / 3, text='t' * i, short_text='ab',
                        floats=np.arange(i, dtype=np.float32) / 4, few=np.arange(i % 5, dtype=np.int32),
                        triple=np.array([1.0, -1.0, i]), leaf=Leaf(k=i, v=-i / 7),
                        leaves=[Leaf(k=j, v=j * 0.25) for j in range(i % 3)])
            w.add_message(channel_id=cid, log_time=1000 + i, publish_time=1000 + i, data=ts.serialize_cdr(msg, 'irispath_test/msg/Probe'))
        w.finish()

    ts = typestore(False)
    with open(out / 'big-endian.mcap', 'wb') as f:
        w = McapWriter(f)
        w.start(profile='ros2', library='rosbags_write.py')
        ids = {}
        for topic, typ, t, msg in messages(ts, False):
            if topic not in ids:
                sid = w.register_schema(name=typ, encoding='ros2msg', data=ts.generate_msgdef(typ, ros_version=2)[0].encode())
                ids[topic] = w.register_channel(topic=topic, message_encoding='cdr', schema_id=sid)
            w.add_message(channel_id=ids[topic], log_time=t, publish_time=t, data=ts.serialize_cdr(msg, typ, little_endian=False))
        w.finish()

    ts = typestore(True)
    with open(out / 'ros1.mcap', 'wb') as f:
        w = McapWriter(f)
        w.start(profile='ros1', library='rosbags_write.py')
        ids = {}
        for topic, typ, t, msg in messages(ts, True):
            if topic not in ids:
                text, md5 = ts.generate_msgdef(typ)
                sid = w.register_schema(name=typ.replace('/msg/', '/'), encoding='ros1msg', data=text.encode())
                ids[topic] = w.register_channel(topic=topic, message_encoding='ros1', schema_id=sid, metadata={'md5sum': md5})
            w.add_message(channel_id=ids[topic], log_time=t, publish_time=t, data=ts.serialize_ros1(msg, typ))
        w.finish()


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    write_ros1(out / 'ros1.bag', None)
    write_ros1(out / 'ros1-bz2.bag', Writer1.CompressionFormat.BZ2)
    write_ros1(out / 'ros1-lz4.bag', Writer1.CompressionFormat.LZ4)
    write_ros2(out / 'ros2-db3', StoragePlugin.SQLITE3)
    write_ros2(out / 'ros2-mcap', StoragePlugin.MCAP)
    write_mcap_variants(out)


if __name__ == '__main__':
    main()
