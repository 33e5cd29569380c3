#!/usr/bin/env python3
"""Peer for `irispath costmap`: reads costmaps.parquet with pyarrow and every file it names
with numpy and Pillow, and checks them against the pairs they came from (the grid formula, the
NaN rule from the warped RGB's alpha, the 16-bit PNG's scale, the statistics). Prints one JSON
object; raises on the first disagreement.

    costmap_check.py PAIRS_DIR OUT MODEL_DIR
"""
import hashlib
import json
import math
import pathlib
import sys

import numpy as np
import pyarrow.parquet as pq
from PIL import Image

COLUMNS = ['run_id', 'ir_stamp_ns', 'npy_path', 'png_path', 'overlay_path', 'bev_path', 'rows',
           'cols', 'patch_px', 'stride', 'speed_mps', 'png_scale', 'bev_cell_m', 'bev_x_min_m',
           'bev_y_min_m', 'model_sha256', 'variant', 'min', 'max', 'mean']


def check(cond, what):
    if not cond:
        raise SystemExit(what)


def main():
    pairs_dir, out, model = (pathlib.Path(a) for a in sys.argv[1:4])
    t = pq.read_table(out / 'costmaps.parquet')
    check(t.column_names == COLUMNS, f'columns {t.column_names}')
    pairs = {r['ir_stamp_ns']: r for r in pq.read_table(pairs_dir / 'pairs.parquet').to_pylist()}
    sha = hashlib.sha256((model / 'model.safetensors').read_bytes()).hexdigest()
    meta = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items()}
    rows = t.to_pylist()
    nan_cells = finite_cells = bev_finite = bev_nan = 0
    for r in rows:
        p = pairs[r['ir_stamp_ns']]
        ir = np.asarray(Image.open(pairs_dir / p['ir_path']))
        rgba = np.asarray(Image.open(pairs_dir / p['rgb_path']))
        h, w = ir.shape
        i, s = r['patch_px'], r['stride']
        check((r['rows'], r['cols']) == (math.floor((h - i) / s + 1), math.floor((w - i) / s + 1)),
              f'grid {r["rows"]}x{r["cols"]} of a {w}x{h} image')
        c = np.load(out / r['npy_path'])
        check(c.dtype == np.float32 and c.shape == (r['rows'], r['cols']), f'{r["npy_path"]}: {c.dtype} {c.shape}')
        for row in range(r['rows']):
            for col in range(r['cols']):
                alpha = rgba[row * s:row * s + i, col * s:col * s + i, 3]
                missing = float((alpha == 0).mean())
                should_nan = r['variant'] in ('fusion', 'rgb') and missing > 0.5
                check(bool(np.isnan(c[row, col])) == should_nan,
                      f'{r["npy_path"]}[{row}, {col}] = {c[row, col]} with {missing:.3f} of the RGB missing')
        nan_cells += int(np.isnan(c).sum())
        finite_cells += int(np.isfinite(c).sum())
        png = np.asarray(Image.open(out / r['png_path'])).astype(np.int64)
        check(png.shape == c.shape, f'png shape {png.shape}')
        expect = np.where(np.isnan(c), 65535, np.clip(np.round(c.astype(np.float64) * r['png_scale']), 0, 65534))
        check((png == expect).all(), f'{r["png_path"]}: {png} vs {expect}')
        ov = Image.open(out / r['overlay_path'])
        check(ov.mode == 'RGB' and ov.size == (w, h), f'overlay {ov.mode} {ov.size}')
        bev = np.load(out / r['bev_path'])
        check(bev.dtype == np.float32 and bev.shape == (100, 100), f'bev {bev.dtype} {bev.shape}')
        fin = bev[np.isfinite(bev)]
        if np.isfinite(c).any():
            lo, hi = float(np.nanmin(c)), float(np.nanmax(c))
            check(((fin >= lo - 1e-6) & (fin <= hi + 1e-6)).all(), 'bev values within the costmap range')
            check(abs(r['min'] - lo) < 1e-6 and abs(r['max'] - hi) < 1e-6, f'min {r["min"]} max {r["max"]}')
            check(abs(r['mean'] - float(np.nanmean(c.astype(np.float64)))) < 1e-6, f'mean {r["mean"]}')
        bev_finite += int(fin.size)
        bev_nan += int(bev.size - fin.size)
        check(r['model_sha256'] == sha, 'model sha256')
        check((r['bev_cell_m'], r['bev_x_min_m'], r['bev_y_min_m']) == (0.2, 0.0, -10.0), 'bev grid')
    print(json.dumps({
        'rows': len(rows), 'pairs': len(pairs), 'nan_cells': nan_cells, 'finite_cells': finite_cells,
        'bev_finite': bev_finite, 'bev_nan': bev_nan, 'metadata': sorted(meta),
        'speeds': [r['speed_mps'] for r in rows],
        'pair_speeds': [pairs[r['ir_stamp_ns']]['speed_mps'] for r in rows],
    }))


if __name__ == '__main__':
    main()
