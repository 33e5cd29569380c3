#!/usr/bin/env python3
"""Peer reader for nuScenes outputs: loads them with the official nuscenes-devkit, calls
get_sample_data for every sample_data, renders one sample_data of every channel with
render_sample_data (map underlay for LiDARs), and reads every LiDAR key frame with
LidarPointCloud.from_file. Prints one JSON object: counts, per-channel renders, and the MD5
of every key-frame cloud (x y z intensity as the devkit keeps them).

    nuscenes_check.py DATAROOT VERSION OUT_DIR
"""
import hashlib
import json
import os
import sys

import matplotlib

matplotlib.use('Agg')
import numpy as np  # noqa: E402
from nuscenes.nuscenes import NuScenes  # noqa: E402
from nuscenes.utils.data_classes import LidarPointCloud  # noqa: E402


def main():
    dataroot, version, out_dir = sys.argv[1], sys.argv[2], sys.argv[3]
    nusc = NuScenes(version=version, dataroot=dataroot, verbose=False)
    out = {'scenes': len(nusc.scene), 'samples': len(nusc.sample), 'sample_data': len(nusc.sample_data),
           'renders': {}, 'clouds': {}, 'camera_sizes': {}}
    for sd in nusc.sample_data:
        path, boxes, intrinsic = nusc.get_sample_data(sd['token'])
        assert os.path.exists(path), path
    channels = sorted({s['channel'] for s in nusc.sensor})
    first = nusc.sample[0]
    for ch in channels:
        token = first['data'][ch]
        target = os.path.join(out_dir, f'{ch}.png')
        nusc.render_sample_data(token, out_path=target, verbose=False)
        out['renders'][ch] = os.path.getsize(target)
    for sample in nusc.sample:
        for ch, token in sample['data'].items():
            sd = nusc.get('sample_data', token)
            if sd['sensor_modality'] == 'lidar':
                pc = LidarPointCloud.from_file(os.path.join(dataroot, sd['filename']))
                out['clouds'][sd['filename']] = hashlib.md5(np.ascontiguousarray(pc.points.T).tobytes()).hexdigest()
            else:
                out['camera_sizes'][sd['filename']] = [sd['width'], sd['height']]
    scene = nusc.scene[0]
    out['scene_samples'] = scene['nbr_samples']
    out['log'] = nusc.get('log', scene['log_token'])['logfile']
    print(json.dumps(out))


if __name__ == '__main__':
    main()
