#!/usr/bin/env python3
"""Peer for the homography that pairs.parquet records: OpenCV re-warps each pair's source RGB
image with the table's own `warp` column and the recorded camera models, and compares the
result with the written rgb/<stamp>.png. Each IR pixel is undistorted with the IR model
(cv2.undistortPointsIter, run to convergence), mapped by H (undistorted IR pixel -> undistorted
RGB pixel), distorted with the RGB model (cv2.projectPoints of the normalised point) and sampled
bilinearly (cv2.remap). Prints one JSON object with, per pair, the mean absolute difference per
channel over the pixels both sides fill, and how many those are.

    pairs_rewarp.py OUT CAMERAS.json

CAMERAS.json: {"ir": {"K": [9], "D": [5]}, "rgb": {"K": [9], "D": [5]},
               "sources": {"<ir_stamp_ns>": "path of the source RGB PNG"}}
"""
import json
import pathlib
import sys

import cv2
import numpy as np
import pyarrow.parquet as pq
from PIL import Image


def model(c):
    return np.array(c['K'], dtype=np.float64).reshape(3, 3), np.array(c['D'], dtype=np.float64)


def rewarp(src, h, ir_k, ir_d, rgb_k, rgb_d, width, height):
    """The source RGB in the IR grid through H; NaN coordinates where H has no point."""
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-14)
    und = cv2.undistortPointsIter(pts, ir_k, ir_d, None, ir_k, criteria).reshape(-1, 2)
    x = np.concatenate([und, np.ones((len(und), 1))], axis=1) @ h.T
    ahead = x[:, 2] > 1e-12
    rgb_und = x[:, :2] / np.where(ahead, x[:, 2], 1.0)[:, None]
    norm = np.concatenate([rgb_und, np.ones((len(rgb_und), 1))], axis=1) @ np.linalg.inv(rgb_k).T
    proj, _ = cv2.projectPoints(norm.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), rgb_k, rgb_d)
    proj = proj.reshape(-1, 2)
    proj[~ahead] = -1e6
    sh, sw = src.shape[:2]
    # Both bilinear neighbours on the image (the writer's rule for a source pixel).
    inside = (proj[:, 0] >= 0) & (proj[:, 1] >= 0) & (proj[:, 0] < sw - 1) & (proj[:, 1] < sh - 1)
    mapx = proj[:, 0].reshape(height, width).astype(np.float32)
    mapy = proj[:, 1].reshape(height, width).astype(np.float32)
    out = cv2.remap(src, mapx, mapy, interpolation=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    return out, inside.reshape(height, width)


def main():
    out = pathlib.Path(sys.argv[1])
    cams = json.loads(pathlib.Path(sys.argv[2]).read_text())
    ir_k, ir_d = model(cams['ir'])
    rgb_k, rgb_d = model(cams['rgb'])
    result = []
    for r in pq.read_table(out / 'pairs.parquet').to_pylist():
        h = np.array(r['warp'], dtype=np.float64).reshape(3, 3)
        written = np.array(Image.open(out / r['rgb_path']))
        src = np.array(Image.open(cams['sources'][str(r['ir_stamp_ns'])]).convert('RGB'))
        height, width = written.shape[:2]
        again, inside = rewarp(src, h, ir_k, ir_d, rgb_k, rgb_d, width, height)
        both = inside & (written[..., 3] == 255)
        diff = np.abs(again.astype(np.float64) - written[..., :3].astype(np.float64))[both]
        result.append({
            'ir_stamp_ns': r['ir_stamp_ns'],
            'compared': int(both.sum()),
            'written_opaque': int((written[..., 3] == 255).sum()),
            'rewarp_inside': int(inside.sum()),
            'mean_abs_diff': diff.mean(axis=0).tolist() if len(diff) else None,
        })
    print(json.dumps({'pairs': result}))


if __name__ == '__main__':
    main()
