#!/usr/bin/env python3
"""Peer reader for the tests: decodes a recording with the `rosbags` library and prints one
JSON object per message: {"topic", "type", "log_time_ns", "msg"} with uint8 arrays as base64,
other arrays as lists and times as {"sec", "nanosec"}, the shape `irispath cat` prints.

    rosbags_dump.py [--limit-per-topic N] [--typestore ros2_humble] PATH [PATH ...]

PATHs are ROS1 bags or one ROS2 bag folder (rosbags' AnyReader), or plain .mcap files, which
are read with the `mcap` library and deserialised by rosbags from their own schemas. Messages
rosbags cannot decode are printed as {"topic", "log_time_ns", "error"}.
"""
import argparse
import base64
import dataclasses
import json
import math
import pathlib
import sys

import numpy as np
from rosbags.highlevel import AnyReader
from peerlib import idl_sections
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore


def plain(value):
    if isinstance(value, np.ndarray):
        if value.dtype == np.uint8:
            return base64.b64encode(value.tobytes()).decode()
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return None if math.isnan(f) or math.isinf(f) else f
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, bytes):
        return base64.b64encode(value).decode()
    if dataclasses.is_dataclass(value):
        # rosbags declares constants (and __msgtype__) as ClassVar-typed fields: not message data.
        return {
            f.name: plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not str(f.type).startswith('ClassVar')
        }
    return value


def emit(out, topic, msgtype, log_time, msg=None, error=None):
    rec = {'topic': topic, 'type': msgtype, 'log_time_ns': log_time}
    if error is not None:
        rec['error'] = error
    else:
        rec['msg'] = plain(msg)
    out.write(json.dumps(rec, allow_nan=False) + '\n')


def dump_mcap(path, store, limit, out):
    from mcap.reader import make_reader

    seen = {}
    typestore = get_typestore(Stores.EMPTY)
    registered = set()
    with open(path, 'rb') as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if limit and seen.get(channel.topic, 0) >= limit:
                continue
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            name = schema.name if schema else ''
            if name.count('/') == 1:
                name = name.replace('/', '/msg/', 1)  # ros1msg schemas name types pkg/Name
            try:
                if name not in registered:
                    text = schema.data.decode()
                    if schema.encoding == 'ros2idl':
                        types = {}
                        for section in idl_sections(text):
                            types.update(get_types_from_idl(section))
                    else:
                        types = get_types_from_msg(text, name)
                    typestore.register(types)
                    registered.add(name)
                if channel.message_encoding == 'ros1':
                    msg = typestore.deserialize_ros1(message.data, name)
                else:
                    msg = typestore.deserialize_cdr(message.data, name)
                emit(out, channel.topic, name, message.log_time, msg)
            except Exception as exc:  # noqa: BLE001 - the test compares failures too
                emit(out, channel.topic, name, message.log_time, error=f'{type(exc).__name__}: {exc}')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('paths', nargs='+', type=pathlib.Path)
    ap.add_argument('--limit-per-topic', type=int, default=0)
    ap.add_argument('--typestore', default='ros2_humble')
    args = ap.parse_args()
    out = sys.stdout
    store = get_typestore(Stores[args.typestore.upper()])
    if all(p.is_file() and p.suffix == '.mcap' for p in args.paths):
        for p in args.paths:
            dump_mcap(p, store, args.limit_per_topic, out)
        return
    seen = {}
    with AnyReader(args.paths, default_typestore=store) as reader:
        for conn, timestamp, raw in reader.messages():
            if args.limit_per_topic and seen.get(conn.topic, 0) >= args.limit_per_topic:
                continue
            seen[conn.topic] = seen.get(conn.topic, 0) + 1
            try:
                msg = reader.deserialize(raw, conn.msgtype)
                emit(out, conn.topic, conn.msgtype, timestamp, msg)
            except Exception as exc:  # noqa: BLE001
                emit(out, conn.topic, conn.msgtype, timestamp, error=f'{type(exc).__name__}: {exc}')


if __name__ == '__main__':
    main()
