#!/usr/bin/env python3
"""Peer judges of irispath releases. Each subcommand prints one JSON object and exits non-zero
when its judge rejects the input.

    release_check.py bagit BAG_DIR                 bagit-python 1.9.0 validates the bag
    release_check.py extract ARCHIVE DEST          Python's tarfile (filter="data") extracts a
                                                   .tar or .tar.zst (zstandard, streamed)
    release_check.py tarinfo ARCHIVE               every member's name, type, mode, mtime, ids
    release_check.py croissant JSONLD              mlcroissant validates it; the `labels` (and
                                                   `costmaps`) records equal the rows of their
                                                   Parquet files read by pyarrow
    release_check.py duckdb DATA_DIR               DuckDB reads the labels, pairs (and costmaps)
                                                   tables run_id=*/*.parquet, hive_partitioning
    release_check.py costmaps DATA_DIR             pyarrow and NumPy read every costmaps partition
    release_check.py nuscenes DATAROOT             nuscenes-devkit: scenes, their logs, samples
"""
import json
import os
import sys
import tarfile


def bagit_cmd(bag_dir):
    import bagit
    bag = bagit.Bag(bag_dir)
    try:
        bag.validate(processes=1)
    except bagit.BagValidationError as e:
        print(json.dumps({'valid': False, 'error': str(e)}))
        sys.exit(1)
    print(json.dumps({'valid': True, 'info': bag.info, 'payload_files': len(list(bag.payload_files())),
                      'algorithms': sorted(bag.algorithms)}))


def open_archive(path):
    if path.endswith('.zst'):
        import zstandard
        f = open(path, 'rb')
        reader = zstandard.ZstdDecompressor().stream_reader(f)
        return tarfile.open(fileobj=reader, mode='r|')
    return tarfile.open(path, mode='r:')


def extract_cmd(archive, dest):
    with open_archive(archive) as t:
        t.extractall(dest, filter='data')
    print(json.dumps({'extracted': sorted(os.listdir(dest))}))


def tarinfo_cmd(archive):
    members = []
    with open_archive(archive) as t:
        for m in t:
            members.append({'name': m.name, 'type': m.type.decode(), 'mode': m.mode, 'mtime': m.mtime,
                            'uid': m.uid, 'gid': m.gid, 'uname': m.uname, 'gname': m.gname, 'size': m.size,
                            'pax': m.pax_headers})
    print(json.dumps({'members': members}))


def compare_records(ds, base, record_set, pattern):
    """The records of `record_set` against the rows of the Parquet files `pattern` matches."""
    import pyarrow.parquet as pq
    import glob
    records = list(ds.records(record_set=record_set))
    files = sorted(glob.glob(os.path.join(base, pattern)))
    rows = []
    # pandas (which mlcroissant reads Parquet with) turns an integer column with nulls into
    # float64 (NaN for null): such columns are compared at float64 precision, and listed.
    widened = set()
    for f in files:
        t = pq.read_table(f)
        for field, col in zip(t.schema, t.columns):
            if str(field.type).startswith(('int', 'uint')) and col.null_count > 0:
                widened.add(field.name)
        rows.extend(t.to_pylist())
    out = {'croissant_records': len(records), 'parquet_rows': len(rows),
           'compared_as_float64': sorted(widened)}

    def norm(v):
        if isinstance(v, bytes):
            return v.decode()
        if v is not None and hasattr(v, 'item'):
            v = v.item()
        if isinstance(v, float) and v != v:
            return None
        return v

    def widen(k, v):
        return float(v) if k in widened and v is not None else v

    got = sorted((json.dumps({k.split('/')[-1]: widen(k.split('/')[-1], norm(v)) for k, v in r.items()}, sort_keys=True)
                  for r in records))
    want = sorted((json.dumps({k: widen(k, norm(v)) for k, v in r.items()}, sort_keys=True) for r in rows))
    out['equal'] = got == want
    if not out['equal']:
        diff = [(a, b) for a, b in zip(got, want) if a != b]
        out['first_difference'] = diff[:1]
    return out


def croissant_cmd(jsonld):
    import mlcroissant as mlc
    ds = mlc.Dataset(jsonld=jsonld)
    names = [r.name for r in ds.metadata.record_sets]
    out = {'name': ds.metadata.name, 'record_sets': names}
    base = os.path.dirname(os.path.abspath(jsonld))
    out.update(compare_records(ds, base, 'labels', 'data/labels/*/part-0.parquet'))
    equal = out['equal']
    if 'costmaps' in names:
        out['costmaps'] = compare_records(ds, base, 'costmaps', 'data/costmaps/run_id=*/part-0.parquet')
        equal = equal and out['costmaps']['equal']
    runs = list(ds.records(record_set='runs'))
    out['runs'] = sorted(r['runs/run_id'].decode() if isinstance(r['runs/run_id'], bytes) else r['runs/run_id']
                         for r in runs)
    print(json.dumps(out))
    if not equal:
        sys.exit(1)


def duckdb_cmd(data_dir):
    import duckdb
    out = {}
    for table in ['labels', 'pairs', 'costmaps']:
        if not os.path.isdir(os.path.join(data_dir, table)):
            continue
        pattern = os.path.join(data_dir, table, 'run_id=*', '*.parquet')
        rows = duckdb.sql(
            f"select run_id, count(*) from read_parquet('{pattern}', hive_partitioning=true) group by run_id order by run_id"
        ).fetchall()
        out[table] = {r: n for r, n in rows}
    print(json.dumps(out))


def costmaps_cmd(data_dir):
    """Every costmaps partition read with pyarrow and NumPy: each row's grid is float32 of its
    rows x cols with its min/max/mean, its bird's-eye grid 100 x 100, its PNGs present."""
    import glob
    import numpy as np
    import pyarrow.parquet as pq
    out = {'runs': {}, 'problems': []}
    for table in sorted(glob.glob(os.path.join(data_dir, 'costmaps', 'run_id=*', 'part-0.parquet'))):
        folder = os.path.dirname(table)
        run = os.path.basename(folder)[len('run_id='):]
        rows = pq.read_table(table).to_pylist()
        shas, finite = set(), 0
        for r in rows:
            grid = np.load(os.path.join(folder, r['npy_path']))
            if grid.dtype != np.float32 or grid.shape != (r['rows'], r['cols']):
                out['problems'].append(f"{r['npy_path']}: {grid.dtype} {grid.shape}")
                continue
            ok = grid[np.isfinite(grid)]
            finite += ok.size
            if ok.size and not np.allclose([ok.min(), ok.max(), ok.mean()], [r['min'], r['max'], r['mean']], rtol=1e-5, atol=1e-6):
                out['problems'].append(f"{r['npy_path']}: min/max/mean {ok.min()} {ok.max()} {ok.mean()} vs the table's {r['min']} {r['max']} {r['mean']}")
            bev = np.load(os.path.join(folder, r['bev_path']))
            if bev.dtype != np.float32 or bev.shape != (100, 100):
                out['problems'].append(f"{r['bev_path']}: {bev.dtype} {bev.shape}")
            for k in ('png_path', 'overlay_path'):
                if not os.path.isfile(os.path.join(folder, r[k])):
                    out['problems'].append(f"{r[k]} missing")
            shas.add(r['model_sha256'])
        out['runs'][run] = {'rows': len(rows), 'finite_cells': int(finite), 'model_sha256': sorted(shas)}
    print(json.dumps(out))
    if out['problems']:
        sys.exit(1)


def nuscenes_cmd(dataroot):
    from nuscenes.nuscenes import NuScenes
    nusc = NuScenes(version='v1.0-trainval', dataroot=dataroot, verbose=False)
    scenes = []
    for s in nusc.scene:
        log = nusc.get('log', s['log_token'])
        n, tok = 0, s['first_sample_token']
        while tok:
            sample = nusc.get('sample', tok)
            for sd in sample['data'].values():
                path = nusc.get_sample_data_path(sd)
                assert os.path.exists(path), path
            n += 1
            tok = sample['next']
        scenes.append({'name': s['name'], 'log': log['logfile'], 'samples': n, 'nbr_samples': s['nbr_samples']})
    print(json.dumps({'scenes': scenes, 'samples': len(nusc.sample), 'sample_data': len(nusc.sample_data),
                      'sensors': len(nusc.sensor), 'maps': len(nusc.map)}))


def main():
    cmd, args = sys.argv[1], sys.argv[2:]
    {'bagit': bagit_cmd, 'extract': extract_cmd, 'tarinfo': tarinfo_cmd, 'croissant': croissant_cmd,
     'duckdb': duckdb_cmd, 'costmaps': costmaps_cmd, 'nuscenes': nuscenes_cmd}[cmd](*args)


if __name__ == '__main__':
    main()
