#!/usr/bin/env python3
"""Peer for the RGB-IR pairs: reads pairs.parquet with pyarrow, and for every pair the three
PNGs with PIL: MD5 of the 16-bit IR counts, the 8-bit rendering recomputed with numpy
(nearest-rank percentiles from the file's metadata) compared pixel for pixel, and the alpha
coverage of the warped RGB. Prints one JSON object.

    pairs_check.py OUT
"""
import hashlib
import json
import math
import pathlib
import sys

import numpy as np
import pyarrow.parquet as pq
from PIL import Image


def nearest_rank(values, q):
    s = np.sort(values, kind='stable')
    rank = max(1, math.ceil(q / 100.0 * len(s)))
    return int(s[rank - 1])


def main():
    out = pathlib.Path(sys.argv[1])
    table = pq.read_table(out / 'pairs.parquet')
    # What pandas and polars users see: the Arrow schema's metadata (pyarrow takes the schema
    # from ARROW:schema); the Parquet footer must carry the same pairs.
    meta = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    footer = {k.decode(): v.decode() for k, v in (pq.read_metadata(out / 'pairs.parquet').metadata or {}).items() if not k.startswith(b'ARROW')}
    if footer != meta:
        raise SystemExit(f'footer metadata {footer} differs from the schema metadata {meta}')
    lo_q, hi_q = float(meta['ir8_low_percentile']), float(meta['ir8_high_percentile'])
    rows = table.to_pylist()
    result = {'rows': len(rows), 'columns': table.column_names, 'metadata': meta, 'pairs': []}
    for r in rows:
        ir = np.array(Image.open(out / r['ir_path'])).astype('<u2')
        ir8 = np.array(Image.open(out / r['ir8_path']))
        rgba = np.array(Image.open(out / r['rgb_path']))
        lo, hi = nearest_rank(ir.ravel(), lo_q), nearest_rank(ir.ravel(), hi_q)
        hi = max(hi, lo)
        expect = np.round((np.clip(ir, lo, hi).astype(np.float64) - lo) / max(hi - lo, 1) * 255.0).astype(np.uint8)
        result['pairs'].append({
            'ir_stamp_ns': r['ir_stamp_ns'], 'rgb_stamp_ns': r['rgb_stamp_ns'], 'dt_ns': r['dt_ns'],
            'warp': r['warp'], 'warp_model': r['warp_model'], 'lighting': r['lighting'],
            'speed_mps': r.get('speed_mps'),
            'ir_md5': hashlib.md5(ir.tobytes()).hexdigest(), 'ir_shape': list(ir.shape),
            'ir8_equal': bool((expect == ir8).all()), 'rgba_shape': list(rgba.shape),
            'alpha_opaque': int((rgba[..., 3] == 255).sum()), 'alpha_clear': int((rgba[..., 3] == 0).sum()),
            'clear_is_black': bool((rgba[rgba[..., 3] == 0][:, :3] == 0).all()),
        })
    print(json.dumps(result))


if __name__ == '__main__':
    main()
