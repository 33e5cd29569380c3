#!/usr/bin/env python3
"""Judge of `irispath model export`: the onnx package checks the graph, ONNX Runtime runs it on
the grid patches of every costmap `irispath costmap` wrote (cut here from the pairs' images
with numpy: IR counts, warped RGB with NaN where alpha is 0) and the costs are compared with
the .npy files. Prints one JSON object.

    onnx_check.py MODEL.onnx PAIRS_DIR COSTMAP_OUT
"""
import json
import pathlib
import sys

import numpy as np
import onnx
import onnxruntime as ort
import pyarrow.parquet as pq
from PIL import Image


def main():
    model_path, pairs_dir, out = (pathlib.Path(a) for a in sys.argv[1:4])
    m = onnx.load(str(model_path))
    onnx.checker.check_model(m)
    inputs = {i.name: [d.dim_param or d.dim_value for d in i.type.tensor_type.shape.dim] for i in m.graph.input}
    outputs = {o.name: [d.dim_param or d.dim_value for d in o.type.tensor_type.shape.dim] for o in m.graph.output}
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(str(model_path), opts, providers=['CPUExecutionProvider'])
    pairs = {r['ir_stamp_ns']: r for r in pq.read_table(pairs_dir / 'pairs.parquet').to_pylist()}
    worst_abs = worst_rel = 0.0
    compared = 0
    for r in pq.read_table(out / 'costmaps.parquet').to_pylist():
        p = pairs[r['ir_stamp_ns']]
        ir = np.asarray(Image.open(pairs_dir / p['ir_path'])).astype(np.float32)
        rgba = np.asarray(Image.open(pairs_dir / p['rgb_path']))
        rgb = rgba[..., :3].astype(np.float32)
        rgb[rgba[..., 3] == 0] = np.nan
        i, s = r['patch_px'], r['stride']
        want = np.load(out / r['npy_path'])
        cells = [(a, b) for a in range(r['rows']) for b in range(r['cols']) if np.isfinite(want[a, b])]
        if not cells:
            continue
        x_ir = np.stack([ir[a * s:a * s + i, b * s:b * s + i][None] for a, b in cells])
        x_rgb = np.stack([rgb[a * s:a * s + i, b * s:b * s + i].transpose(2, 0, 1) for a, b in cells])
        speed = np.full((len(cells), 1), r['speed_mps'], dtype=np.float32)
        got = sess.run(['cost'], {'rgb': x_rgb, 'ir': x_ir, 'speed': speed})[0][:, 0]
        ref = np.array([want[a, b] for a, b in cells], dtype=np.float64)
        diff = np.abs(got.astype(np.float64) - ref)
        worst_abs = max(worst_abs, float(diff.max()))
        worst_rel = max(worst_rel, float((diff / np.maximum(np.abs(ref), 1e-12)).max()))
        compared += len(cells)
    names = sorted(t.name for t in m.graph.initializer)
    print(json.dumps({
        'inputs': inputs, 'outputs': outputs, 'compared': compared,
        'max_abs_diff': worst_abs, 'max_rel_diff': worst_rel,
        'opset': [o.version for o in m.opset_import],
        'initializers': names,
    }))


if __name__ == '__main__':
    main()
