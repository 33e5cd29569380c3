#!/usr/bin/env python3
"""Peer reader for KITTI outputs: loads them with pykitti and prints one JSON object with what
pykitti sees, plus MD5 sums of every image and cloud as numpy arrays (16-bit IR read at full
depth with PIL, since pykitti converts gray cameras to 8 bit).

    kitti_check.py raw BASE DATE DRIVE
    kitti_check.py odometry BASE SEQUENCE
"""
import hashlib
import json
import sys

import numpy as np
import pykitti
from PIL import Image


def md5(a):
    return hashlib.md5(np.ascontiguousarray(a).tobytes()).hexdigest()


def image(path):
    im = Image.open(path)
    a = np.array(im)
    if a.dtype != np.uint8:
        a = a.astype('<u2')
    return {'mode': im.mode, 'shape': list(a.shape), 'md5': md5(a)}


def raw(base, date, drive):
    d = pykitti.raw(base, date, drive)
    out = {'frames': len(d), 'timestamps': len(d.timestamps)}
    out['cam0'] = [image(f) for f in d.cam0_files]
    out['cam2'] = [image(f) for f in d.cam2_files]
    out['velo'] = [md5(v) for v in d.velo]
    out['velo_points'] = [int(v.shape[0]) for v in d.velo]
    out['oxts'] = len(d.oxts)
    out['first_oxts_pose'] = d.oxts[0].T_w_imu.tolist()
    out['first_oxts_packet'] = list(d.oxts[0].packet)
    # Touch the loaders pykitti users call.
    _ = d.get_cam0(0), d.get_cam2(0), d.get_velo(0)
    c = d.calib
    out['calib'] = {'K_cam0': c.K_cam0.tolist(), 'K_cam2': c.K_cam2.tolist(), 'T_cam0_velo': c.T_cam0_velo.tolist(),
                    'T_cam0_velo_unrect': c.T_cam0_velo_unrect.tolist(), 'T_velo_imu': c.T_velo_imu.tolist()}
    out['first_timestamp'] = d.timestamps[0].isoformat()
    return out


def odometry(base, sequence):
    d = pykitti.odometry(base, sequence)
    out = {'frames': len(d), 'times': [float(t.total_seconds()) for t in d.timestamps]}
    out['cam0'] = [image(f) for f in d.cam0_files]
    out['cam2'] = [image(f) for f in d.cam2_files]
    out['velo'] = [md5(v) for v in d.velo]
    out['poses'] = [p.tolist() for p in d.poses]
    _ = d.get_cam0(0), d.get_cam2(0), d.get_velo(0)
    c = d.calib
    out['calib'] = {'P_rect_00': c.P_rect_00.tolist(), 'P_rect_20': c.P_rect_20.tolist(), 'T_cam0_velo': c.T_cam0_velo.tolist()}
    return out


def main():
    kind = sys.argv[1]
    out = raw(sys.argv[2], sys.argv[3], sys.argv[4]) if kind == 'raw' else odometry(sys.argv[2], sys.argv[3])
    print(json.dumps(out))


if __name__ == '__main__':
    main()
