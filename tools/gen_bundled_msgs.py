#!/usr/bin/env python3
"""Writes the standard message definitions that irispath bundles (ingest/msgs/) for recordings
that carry none (ROS2 db3 files before Iron, MCAP files with empty schemas).

The definitions are the public ROS interface files; this script renders them as `.msg` text from
the type stores of the `rosbags` library (ROS1 Noetic, ROS2 Jazzy), so that the bundled set and
the peer the tests compare against agree field for field. Run it from the repository root with a
Python that has rosbags installed; the livox_ros_driver(2) and ROS1 tf2_msgs definitions, which
no store carries, are kept by hand under ingest/msgs/ and left alone.
"""
import pathlib
import sys

from rosbags.typesys import Stores, get_typestore

ROS2_PACKAGES = ['builtin_interfaces', 'std_msgs', 'geometry_msgs', 'sensor_msgs', 'nav_msgs',
                 'tf2_msgs', 'rcl_interfaces', 'rosgraph_msgs', 'service_msgs',
                 'unique_identifier_msgs', 'diagnostic_msgs', 'rosbag2_interfaces']
ROS1_PACKAGES = ['std_msgs', 'geometry_msgs', 'sensor_msgs', 'nav_msgs', 'rosgraph_msgs',
                 'diagnostic_msgs']


def spell(node, ros1):
    kind, spec = node
    kind = int(kind)
    if kind == 1:  # BASE
        name, bound = spec
        return f'{name}<={bound}' if bound else name
    if kind == 2:  # NAME
        if ros1 and spec == 'builtin_interfaces/msg/Time':
            return 'time'
        if ros1 and spec == 'builtin_interfaces/msg/Duration':
            return 'duration'
        pkg, _, short = spec.split('/')
        return f'{pkg}/{short}'
    if kind == 3:  # ARRAY
        sub, length = spec
        return f'{spell(sub, ros1)}[{length}]'
    if kind == 4:  # SEQUENCE
        sub, bound = spec
        return f'{spell(sub, ros1)}[<={bound}]' if bound else f'{spell(sub, ros1)}[]'
    raise ValueError(node)


def render(consts, fields, ros1):
    lines = []
    for name, typ, value in consts:
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        elif typ == 'string':
            value = repr(value) if not ros1 else value
        lines.append(f'{typ} {name}={value}')
    for name, node in fields:
        if not ros1 and name == 'structure_needs_at_least_one_member':
            continue
        lines.append(f'{spell(node, ros1)} {name}')
    return '\n'.join(lines) + '\n'


def write(store, packages, root, ros1):
    ts = get_typestore(store)
    count = 0
    for full, (consts, fields) in sorted(ts.fielddefs.items()):
        pkg, kind, short = full.split('/')
        if pkg not in packages:
            continue
        path = root / pkg / kind / f'{short}.msg'
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(render(consts, fields, ros1))
        count += 1
    return count


def main():
    base = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else 'ingest/msgs')
    n2 = write(Stores.ROS2_JAZZY, ROS2_PACKAGES, base / 'ros2', ros1=False)
    n1 = write(Stores.ROS1_NOETIC, ROS1_PACKAGES, base / 'ros1', ros1=True)
    print(f'wrote {n2} ROS2 and {n1} ROS1 definitions under {base}')


if __name__ == '__main__':
    main()
