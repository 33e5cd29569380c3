#!/usr/bin/env python3
"""Release build benchmark: `irispath release build` of two runs against converting them one
after another with the existing commands (`convert --to kitti-raw --to kitti-odometry --to
nuscenes`, `pairs`, `labels` per run), results as ratios in BENCHMARKS.md.

    python3 benches/release.py [--seconds S] [--rgb-size WxH] [--repeat N] [--bin PATH] [--keep DIR]

Inputs: two synthetic runs (`irispath synth`, a day and a night run, ROS1 uncompressed). The
sequential side writes the same layouts (drive/sequence numbered like the release) but no bag:
the release side additionally merges, hashes every payload file twice (SHA-256 and SHA-512),
writes the tag files and the tar, and digests the input recordings. Wall times, page cache warm,
best of --repeat.
"""
import argparse
import os
import pathlib
import shutil

from benchlib import du, parse_args, release_toml, run, timed




def main():
    ap = argparse.ArgumentParser()
    a, work = parse_args(ap, 'irispath-release-bench-', repeat=1)
    b = a.bin
    manifests = []
    for name, night in [('day', False), ('night', True)]:
        d = work / 'runs' / name
        d.mkdir(parents=True, exist_ok=True)
        bag = d / 'run.bag'
        if not bag.exists():
            cmd = [b, 'synth', bag, '--format', 'ros1', '--seconds', a.seconds, '--rgb-size', a.rgb_size]
            run(cmd + (['--night'] if night else []))
        manifests.append(d / 'run.run.toml')
    inputs = sum(os.path.getsize(m.parent / 'run.bag') for m in manifests)
    for c in ['none', 'zstd']:
        (work / f'release-{c}.toml').write_text(release_toml('bench', ['runs/day/run.run.toml', 'runs/night/run.run.toml'], f'compression = "{c}"\n'))

    def sequential():
        out = work / 'sequential'
        shutil.rmtree(out, ignore_errors=True)
        for i, m in enumerate(manifests):
            o = out / m.parent.name
            run([b, 'convert', m, '--to', 'kitti-raw', '--to', 'kitti-odometry', '--to', 'nuscenes', '-o', o,
                 '--drive', i + 1, '--sequence', i])
            run([b, 'pairs', m, '-o', o / 'pairs'])
            run([b, 'labels', m, '-o', o / 'labels' / 'labels.parquet'])

    def release(compression, threads=None):
        def go():
            out = work / f'dist-{compression}-{threads}'
            shutil.rmtree(out, ignore_errors=True)
            t = ['--threads', threads] if threads else []
            run([b, *t, 'release', 'build', work / f'release-{compression}.toml', '-o', out])
        return go

    seq, seq_cpu = timed(sequential, a.repeat)
    rel, rel_cpu = timed(release('none'), a.repeat)
    rel1, _ = timed(release('none', 1), a.repeat)
    zst, zst_cpu = timed(release('zstd'), a.repeat)
    payload = du(work / 'dist-none-None' / 'bench-1.0.0' / 'data')
    tar = os.path.getsize(work / 'dist-none-None' / 'bench-1.0.0.tar')
    zsize = os.path.getsize(work / 'dist-zstd-None' / 'bench-1.0.0.tar.zst')
    print(f'inputs: 2 runs, {inputs / 1e6:.1f} MB of recordings; payload {payload / 1e6:.1f} MB, tar {tar / 1e6:.1f} MB, '
          f'tar.zst {zsize / 1e6:.1f} MB ({zsize / tar:.3f} of the tar); load average (1 min) at the end: {os.getloadavg()[0]:.1f}')
    print(f'convert + pairs + labels, one run after another: {seq:.2f} s wall, {seq_cpu:.2f} s CPU')
    print(f'release build (all cores, tar):                  {rel:.2f} s wall, {rel_cpu:.2f} s CPU -> '
          f'{seq / rel:.2f}x the sequential commands\' speed, {rel_cpu / seq_cpu:.2f}x their CPU')
    print(f'release build --threads 1 (tar):                 {rel1:.2f} s wall -> {rel1 / rel:.2f}x speedup from the second core')
    print(f'release build (all cores, tar.zst):              {zst:.2f} s wall, {zst_cpu:.2f} s CPU -> {seq / zst:.2f}x')
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    main()
