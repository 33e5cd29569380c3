#!/usr/bin/env python3
"""Benchmark of the model (issue 10): training samples per second and seconds per epoch for the
fusion variant at 64 px on 2 threads, and the `costmap` command as a whole (start-up and image
I/O included) against ONNX Runtime's inference alone on the exported model, same patches, 2
threads (ONNX Runtime at batch 16 and 64, the faster taken). Run with the peer venv's Python (it
imports onnxruntime):

    target/peers/venv/bin/python benches/model.py [--irispath target/release/irispath] [--seconds 8] [--epochs 2] [--rounds 3]

The costmap and ONNX Runtime are timed alternately in each round; the median ratio and the range
are printed with every round.
"""
import argparse
import json
import pathlib
import tempfile
import time

import numpy as np
import onnxruntime as ort
import pyarrow.parquet as pq
from PIL import Image

from benchlib import ROOT, run


def patches(data, cm):
    pairs = {r['ir_stamp_ns']: r for r in pq.read_table(data / 'pairs/pairs.parquet').to_pylist()}
    rgbs, irs, speeds = [], [], []
    for r in pq.read_table(cm / 'costmaps.parquet').to_pylist():
        p = pairs[r['ir_stamp_ns']]
        i, s = r['patch_px'], r['stride']
        ir = np.asarray(Image.open(data / 'pairs' / p['ir_path'])).astype(np.float32)
        rgba = np.asarray(Image.open(data / 'pairs' / p['rgb_path']))
        rgb = rgba[..., :3].astype(np.float32)
        rgb[rgba[..., 3] == 0] = np.nan
        for a in range(r['rows']):
            for b in range(r['cols']):
                irs.append(ir[a * s:a * s + i, b * s:b * s + i][None])
                rgbs.append(rgb[a * s:a * s + i, b * s:b * s + i].transpose(2, 0, 1))
                speeds.append([r['speed_mps']])
    return {'rgb': np.stack(rgbs), 'ir': np.stack(irs), 'speed': np.array(speeds, np.float32)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--irispath', default=str(ROOT / 'target/release/irispath'))
    ap.add_argument('--seconds', type=float, default=8.0)
    ap.add_argument('--epochs', type=int, default=2)
    ap.add_argument('--rounds', type=int, default=3)
    a = ap.parse_args()
    bin_ = [a.irispath, '--threads', '2']
    with tempfile.TemporaryDirectory() as tmp:
        t = pathlib.Path(tmp)
        data = t / 'data'
        data.mkdir()
        run(bin_ + ['synth', data / 'run.bag', '--format', 'ros1', '--seconds', a.seconds, '--rgb-size', '384x288'])
        run(bin_ + ['pairs', data / 'run.run.toml', '-o', data / 'pairs'])
        run(bin_ + ['labels', data / 'run.run.toml', '--hop-s', '0.25', '-o', data / 'labels.parquet'])
        run(bin_ + ['train', data, '-o', t / 'model', '--patch-px', '64', '--epochs', a.epochs, '--batch', '8',
                    '--val-block-s', '2.5', '--val-fraction', '0.4'])
        rep = json.loads((t / 'model/training.json').read_text())
        run(bin_ + ['model', 'export', t / 'model', '-o', t / 'model.onnx'])
        o = ort.SessionOptions()
        o.intra_op_num_threads = 2
        o.inter_op_num_threads = 1
        sess = ort.InferenceSession(str(t / 'model.onnx'), o, providers=['CPUExecutionProvider'])
        rounds = []
        x = None
        # Rounds of costmap then ONNX Runtime, alternately: the other tenants of a shared
        # machine move either side's time by +-20 % within minutes, so one pair says little.
        for r in range(a.rounds):
            out = t / f'cm{r}'
            t0 = time.perf_counter()
            run(bin_ + ['costmap', data, '-o', out, '--model', t / 'model'])
            costmap_s = time.perf_counter() - t0
            if x is None:
                x = patches(data, out)
            n = len(x['speed'])
            # ONNX Runtime at both batch sizes (16, and `costmap`'s 64): the faster one is the peer.
            ort_by_batch = {}
            for batch in (16, 64):
                t0 = time.perf_counter()
                for k in range(0, n, batch):
                    sess.run(['cost'], {name: v[k:k + batch] for name, v in x.items()})
                ort_by_batch[batch] = round(time.perf_counter() - t0, 2)
            ort_s = min(ort_by_batch.values())
            rounds.append({'costmap_seconds': round(costmap_s, 2),
                           'onnxruntime_seconds_by_batch': ort_by_batch,
                           'onnxruntime_seconds': round(ort_s, 2),
                           'costmap_vs_onnxruntime': round(ort_s / costmap_s, 3)})
    ratios = sorted(r['costmap_vs_onnxruntime'] for r in rounds)
    print(json.dumps({
        'train_samples': rep['train_samples'], 'val_samples': rep['val_samples'],
        'epoch_seconds': [round(e['seconds'], 2) for e in rep['epochs']],
        'train_samples_per_second': round(rep['samples_per_second'], 2),
        'costmap_patches': n, 'rounds': rounds,
        'costmap_vs_onnxruntime_median': ratios[len(ratios) // 2],
        'costmap_vs_onnxruntime_range': [ratios[0], ratios[-1]],
    }))


if __name__ == '__main__':
    main()
