#!/usr/bin/env python3
"""Ingest benchmarks, irispath side by side with its peer in one run (results: BENCHMARKS.md).

    python3 benches/ingest.py [--quick] [--keep DIR]

Needs the release binary (cargo build --release -p irispath-cli) and the peer venv
(scripts/peers.sh). Measures, on synthetic full-size Copernicus runs (2048x1536 RGB):
 1. `irispath inspect --verify` over an uncompressed ROS1 bag of several hundred MB, against the
    rosbags Python reader merely iterating the raw messages of the same file (page cache warm
    for both; best of N runs each).
 2. bz2 (ROS1) and zstd (MCAP) chunk decompression: `inspect --verify` with --threads 1 against
    --threads 2.
 3. Peak private memory (RssAnon, sampled every 2 ms; file-backed mmap pages excluded) of
    `inspect --verify` on a ~2 GB bag, with VmHWM (which counts mapped file pages) beside it.
 4. bz2 on one thread: `irispath --threads 1 inspect --verify` of the bz2 bag against the Rust
    `rosbag` crate (benches/rosbag-peer, built here with cargo) decompressing every chunk and
    walking every message record of the same file.
"""
import argparse
import json
import os
import resource
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / 'target' / 'release' / 'irispath'
PEER = ROOT / 'benches' / 'rosbag-peer'
PY = os.environ.get('IRISPATH_PYTHON', str(ROOT / 'target' / 'peers' / 'venv' / 'bin' / 'python'))

ROSBAGS_ITERATE = """
import sys
from pathlib import Path
from rosbags.rosbag1 import Reader
n = b = 0
with Reader(Path(sys.argv[1])) as r:
    for conn, t, raw in r.messages():
        n += 1
        b += len(raw)
print(n, b)
"""


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)


def best_time(cmd, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = run(cmd).stdout
        times.append(time.perf_counter() - t0)
    return min(times), out


def synth(out, fmt, seconds, size='2048x1536'):
    if not out.exists():
        run([str(BIN), 'synth', str(out), '--format', fmt, '--seconds', str(seconds), '--rgb-size', size])
    return out


def size_of(p):
    if p.is_dir():
        return sum(f.stat().st_size for f in p.rglob('*') if f.is_file())
    return p.stat().st_size


def warm(path):
    # Read the file once so both readers start from the page cache.
    for f in ([path] if path.is_file() else sorted(path.rglob('*'))):
        if f.is_file():
            with open(f, 'rb') as h:
                while h.read(1 << 24):
                    pass


def peak_memory(cmd):
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    peak = {'anon': 0, 'hwm': 0}
    status = pathlib.Path(f'/proc/{proc.pid}/status')

    def sample():
        while proc.poll() is None:
            try:
                for line in status.read_text().splitlines():
                    if line.startswith('RssAnon:'):
                        peak['anon'] = max(peak['anon'], int(line.split()[1]) * 1024)
                    elif line.startswith('VmHWM:'):
                        peak['hwm'] = max(peak['hwm'], int(line.split()[1]) * 1024)
            except (FileNotFoundError, ProcessLookupError):
                break
            time.sleep(0.002)

    t = threading.Thread(target=sample)
    t.start()
    proc.wait()
    t.join()
    if proc.returncode != 0:
        raise SystemExit(f'{cmd} failed: {proc.stderr.read().decode()}')
    return peak


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--quick', action='store_true', help='smaller files (a smoke run, not for BENCHMARKS.md)')
    ap.add_argument('--keep', type=pathlib.Path, help='folder to keep the synthetic bags in (reused)')
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--only', nargs='+', choices=['verify', 'parallel', 'bz2', 'memory'],
                    default=['verify', 'parallel', 'bz2', 'memory'], help='sections to run')
    args = ap.parse_args()
    if not BIN.exists():
        raise SystemExit('build first: cargo build --release -p irispath-cli')
    work = args.keep or pathlib.Path(tempfile.mkdtemp(prefix='irispath-bench-'))
    work.mkdir(parents=True, exist_ok=True)
    scale = 0.25 if args.quick else 1.0
    results = {'cpus': os.cpu_count()}

    # 1. inspect --verify against rosbags iterating raw messages.
    if 'verify' in args.only:
        verify_vs_rosbags(work, scale, args, results)
    # 2. Parallel decompression: one thread against two.
    if 'parallel' in args.only:
        parallel(work, scale, args, results)
    # 4. bz2 on one thread against the rosbag crate (which also decompresses every chunk).
    if 'bz2' in args.only:
        bz2_vs_rosbag_crate(work, scale, args, results)
    # 3. Peak private memory on a large bag.
    if 'memory' in args.only:
        memory(work, scale, results)
    print(json.dumps(results, indent=2))
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)


def verify_vs_rosbags(work, scale, args, results):
    bag = synth(work / 'plain.bag', 'ros1', 4.0 * scale)
    warm(bag)
    ours, out = best_time([str(BIN), 'inspect', '--verify', '--json', str(bag)], args.repeat)
    report = json.loads(out)
    assert sum(t['decode_errors'] for t in report['topics']) == 0
    theirs, out2 = best_time([PY, '-c', ROSBAGS_ITERATE, str(bag)], args.repeat)
    n_theirs = int(out2.split()[0])
    assert n_theirs == report['message_count'], (n_theirs, report['message_count'])
    results['verify_vs_rosbags'] = {
        'bag_bytes': size_of(bag), 'messages': report['message_count'],
        'irispath_s': ours, 'rosbags_iterate_s': theirs, 'speedup': theirs / ours,
    }


def parallel(work, scale, args, results):
    for name, fmt, path in [('bz2', 'ros1-bz2', work / 'bz2.bag'), ('zstd', 'mcap', work / 'zstd.mcap')]:
        synth(path, fmt, 2.0 * scale)
        warm(path)
        one, _ = best_time([str(BIN), '--threads', '1', 'inspect', '--verify', str(path)], args.repeat)
        two, _ = best_time([str(BIN), '--threads', '2', 'inspect', '--verify', str(path)], args.repeat)
        results[f'parallel_{name}'] = {'file_bytes': size_of(path), 'one_thread_s': one, 'two_threads_s': two, 'speedup': one / two}


def best_cpu(cmd, repeat):
    """Least CPU time (user + system, from the child's rusage) over `repeat` runs, and the
    output: steadier than wall time on a machine other work shares."""
    best, out = None, None
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = run(cmd).stdout
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = cpu if best is None else min(best, cpu)
    return best, out


def bz2_vs_rosbag_crate(work, scale, args, results):
    run(['cargo', 'build', '--release', '--quiet', '--manifest-path', str(PEER / 'Cargo.toml')])
    peer_bin = PEER / 'target' / 'release' / 'rosbag-peer'
    bz2 = synth(work / 'bz2.bag', 'ros1-bz2', 2.0 * scale)
    warm(bz2)
    ours_cmd = [str(BIN), '--threads', '1', 'inspect', '--verify', '--json', str(bz2)]
    ours, out = best_time(ours_cmd, args.repeat)
    report = json.loads(out)
    assert sum(t['decode_errors'] for t in report['topics']) == 0
    theirs, out2 = best_time([str(peer_bin), str(bz2)], args.repeat)
    assert int(out2.split()[0]) == report['message_count'], (out2, report['message_count'])
    ours_cpu, _ = best_cpu(ours_cmd, args.repeat)
    theirs_cpu, _ = best_cpu([str(peer_bin), str(bz2)], args.repeat)
    results['bz2_one_thread_vs_rosbag_crate'] = {
        'file_bytes': size_of(bz2), 'messages': report['message_count'],
        'irispath_s': ours, 'rosbag_crate_s': theirs, 'ratio_irispath_over_rosbag': ours / theirs,
        'irispath_cpu_s': ours_cpu, 'rosbag_crate_cpu_s': theirs_cpu,
        'cpu_ratio_irispath_over_rosbag': ours_cpu / theirs_cpu,
    }


def memory(work, scale, results):
    big = synth(work / 'big.bag', 'ros1', 15.0 * scale)
    warm(big)
    peak = peak_memory([str(BIN), 'inspect', '--verify', str(big)])
    results['memory'] = {'bag_bytes': size_of(big), 'peak_private_bytes': peak['anon'], 'peak_rss_with_mapped_bytes': peak['hwm']}
    # The same on a zstd MCAP, where chunks are decompressed into private buffers.
    zstd = synth(work / 'zstd.mcap', 'mcap', 2.0 * scale)
    peak = peak_memory([str(BIN), 'inspect', '--verify', str(zstd)])
    results['memory_zstd'] = {'file_bytes': size_of(zstd), 'peak_private_bytes': peak['anon'], 'peak_rss_with_mapped_bytes': peak['hwm']}


if __name__ == '__main__':
    sys.exit(main())
