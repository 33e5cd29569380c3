#!/usr/bin/env python3
"""KITTI raw conversion benchmark: `irispath convert --to kitti-raw` against a plain Python
script with rosbags + OpenCV + numpy writing the same synced images and clouds (results:
BENCHMARKS.md).

    python3 benches/kitti.py [--quick] [--keep DIR]

Both read the same uncompressed ROS1 bag (a synthetic full-size Copernicus run: 2048x1536 RGB,
640x512 IR, VLP-32C, Mid360, HAP). The peer writes exactly the frames irispath chose (it reads
irispath's timestamps files to know which message goes to frame i; that lookup is not timed):
IR as 16-bit PNG, RGB as 8-bit PNG (cv2.imwrite defaults), the three clouds as N x 4 float32
.bin. Timed: reading, deserialising, encoding and writing. Also compared: the PNG sizes.
"""
import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / 'target' / 'release' / 'irispath'
PY = os.environ.get('IRISPATH_PYTHON', str(ROOT / 'target' / 'peers' / 'venv' / 'bin' / 'python'))

PEER = r'''
import sys, pathlib, datetime
import numpy as np, cv2
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
bag, drive, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
IST = datetime.timezone(datetime.timedelta(hours=5, minutes=30))
def stamps(stream):
    res = []
    for line in (drive / stream / 'timestamps.txt').read_text().splitlines():
        d, frac = line.split('.')
        t = datetime.datetime.strptime(d, '%Y-%m-%d %H:%M:%S').replace(tzinfo=IST)
        res.append(int(t.timestamp()) * 10**9 + int(frac))
    return res
streams = {'/thermal/image_raw': 'image_00', '/camera/rgb/image_raw': 'image_02', '/velodyne_points': 'velodyne_points',
           '/livox/lidar': 'mid360_points', '/livox/hap/points': 'hap_points'}
want = {topic: {t: i for i, t in enumerate(stamps(s))} for topic, s in streams.items()}
for s in streams.values():
    (out / s / 'data').mkdir(parents=True, exist_ok=True)
import time
t0 = time.perf_counter()
n = 0
with AnyReader([bag]) as reader:
    conns = [c for c in reader.connections if c.topic in streams]
    for conn, _, raw in reader.messages(connections=conns):
        msg = reader.deserialize(raw, conn.msgtype)
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        frame = want[conn.topic].get(stamp)
        if frame is None:
            continue
        folder = out / streams[conn.topic] / 'data'
        if conn.msgtype == 'sensor_msgs/msg/Image':
            if msg.encoding == 'mono16':
                img = msg.data.view('<u2').reshape(msg.height, msg.width)
            else:
                img = cv2.cvtColor(msg.data.reshape(msg.height, msg.width, 3), cv2.COLOR_RGB2BGR)
            cv2.imwrite(str(folder / f'{frame:010d}.png'), img)
        elif conn.msgtype == 'sensor_msgs/msg/PointCloud2':
            fields = {f.name: f.offset for f in msg.fields}
            dt = np.dtype({'names': ['x', 'y', 'z', 'intensity'], 'formats': ['<f4'] * 4,
                           'offsets': [fields['x'], fields['y'], fields['z'], fields['intensity']], 'itemsize': msg.point_step})
            pts = np.frombuffer(msg.data, dtype=dt)
            arr = np.stack([pts['x'], pts['y'], pts['z'], np.clip(pts['intensity'] / 255.0, 0, 1)], axis=1).astype('<f4')
            arr.tofile(folder / f'{frame:010d}.bin')
        else:
            pts = msg.points
            arr = np.array([[p.x, p.y, p.z, p.reflectivity / 255.0] for p in pts], dtype='<f4')
            arr.tofile(folder / f'{frame:010d}.bin')
        n += 1
print(time.perf_counter() - t0, n)
'''


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True)


def png_bytes(folder):
    return sum(f.stat().st_size for f in folder.glob('*.png'))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--quick', action='store_true')
    ap.add_argument('--keep', type=pathlib.Path)
    args = ap.parse_args()
    work = args.keep or pathlib.Path(tempfile.mkdtemp(prefix='irispath-kitti-bench-'))
    work.mkdir(parents=True, exist_ok=True)
    seconds = 1.0 if args.quick else 4.0
    bag = work / 'kitti.bag'
    if not bag.exists():
        run([str(BIN), 'synth', str(bag), '--format', 'ros1', '--seconds', str(seconds)])
    manifest = work / 'kitti.run.toml'
    with open(bag, 'rb') as h:
        while h.read(1 << 24):
            pass
    out = work / 'ours'
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    run([str(BIN), 'convert', str(manifest), '--to', 'kitti-raw', '-o', str(out)])
    ours = time.perf_counter() - t0
    drive = out / 'kitti-raw' / '2024_03_14' / '2024_03_14_drive_0001_sync'
    peer_out = work / 'peer'
    shutil.rmtree(peer_out, ignore_errors=True)
    theirs, n = run([PY, '-c', PEER, str(bag), str(drive), str(peer_out)]).stdout.split()
    theirs = float(theirs)
    frames = len((drive / 'image_00' / 'timestamps.txt').read_text().splitlines())
    sizes = {s: {'irispath': png_bytes(drive / s / 'data'), 'opencv': png_bytes(peer_out / s / 'data')} for s in ['image_00', 'image_02']}
    for s in sizes.values():
        s['ratio'] = s['irispath'] / s['opencv']
    print(json.dumps({
        'bag_bytes': bag.stat().st_size, 'frames': frames, 'peer_messages_written': int(n),
        'irispath_s': ours, 'peer_s': theirs, 'speedup': theirs / ours, 'png_sizes': sizes,
    }, indent=2))
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    sys.exit(main())
