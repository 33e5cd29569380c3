#!/usr/bin/env python3
"""Peer for the pseudo-labels: reads labels.parquet with pyarrow and with DuckDB, reads the IMU
of the recording with rosbags, rotates the specific force to the gravity-aligned vertical with
each sample's orientation, and recomputes every window's PSD band area with
scipy.signal.welch + scipy.integrate.trapezoid using the options in the file's key-value
metadata. Prints one JSON object.

    labels_check.py RECORDING LABELS.parquet
"""
import json
import pathlib
import sys

import duckdb
import numpy as np
import pyarrow.parquet as pq
from rosbags.highlevel import AnyReader
from scipy import integrate, signal


def rotate(q, v):
    """Rotate vector v by unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def main():
    recording, table = pathlib.Path(sys.argv[1]), sys.argv[2]
    t = pq.read_table(table)
    # What pandas and polars users see: the Arrow schema's metadata (pyarrow takes the schema
    # from ARROW:schema); the Parquet footer must carry the same pairs.
    meta = {k.decode(): v.decode() for k, v in (t.schema.metadata or {}).items()}
    footer = {k.decode(): v.decode() for k, v in (pq.read_metadata(table).metadata or {}).items() if not k.startswith(b'ARROW')}
    if footer != meta:
        raise SystemExit(f'footer metadata {footer} differs from the schema metadata {meta}')
    stamps, vertical = [], []
    with AnyReader([recording]) as reader:
        conns = [c for c in reader.connections if c.msgtype == 'sensor_msgs/msg/Imu']
        for conn, _, raw in reader.messages(connections=conns):
            m = reader.deserialize(raw, conn.msgtype)
            q = (m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w)
            a = np.array([m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z])
            stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            vertical.append(rotate(q, a)[2])
    order = np.argsort(stamps, kind='stable')
    stamps = np.array(stamps, dtype=np.int64)[order]
    vertical = np.array(vertical)[order]
    rows = t.to_pylist()
    lo, hi = float(meta['psd_band_lo_hz']), float(meta['psd_band_hi_hz'])
    detrend = meta['psd_detrend']
    scipy_area = {}
    for r in rows:
        key = r['stamp_ns']
        if key in scipy_area:
            continue
        sel = (stamps >= r['window_start_ns']) & (stamps < r['window_end_ns'])
        x, ts = vertical[sel], stamps[sel]
        fs = (len(ts) - 1) / ((ts[-1] - ts[0]) * 1e-9)
        f, p = signal.welch(x, fs=fs, window=meta['psd_window'], nperseg=int(meta['psd_nperseg']),
                            noverlap=int(meta['psd_noverlap']), detrend=False if detrend == 'none' else detrend)
        band = (f >= lo - 1e-9 * (f[1] - f[0])) & (f <= hi + 1e-9 * (f[1] - f[0]))
        if meta['psd_integration'] == 'trapezoid':
            area = integrate.trapezoid(p[band], f[band])
        else:
            area = p[band].sum() * (f[1] - f[0])
        scipy_area[key] = {'area': float(area), 'fs': float(fs), 'samples': int(len(x))}
    con = duckdb.connect()
    by_camera = con.execute(f"SELECT camera, count(*), count(patch_u), avg(cost) FROM read_parquet('{table}') GROUP BY camera ORDER BY camera").fetchall()
    print(json.dumps({
        'rows': t.num_rows, 'columns': t.column_names, 'metadata': meta,
        'scipy': {str(k): v for k, v in scipy_area.items()},
        'duckdb': [[c, n, seen, avg] for c, n, seen, avg in by_camera],
    }))


if __name__ == '__main__':
    main()
