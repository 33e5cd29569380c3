#!/usr/bin/env python3
"""Sharded release benchmark (issue 12): the overhead of sharding, and the merge time against
the release size, results as ratios in BENCHMARKS.md.

    python3 benches/shards.py [--runs R] [--shards N] [--seconds S] [--rgb-size WxH] [--repeat K] [--bin PATH] [--keep DIR]

Inputs: R synthetic runs (`irispath synth`, ROS1 uncompressed, alternately day and night, seeds
1..R, ids made unique). Side by side in one process of this script, page cache warm, best of
--repeat:

1. `release build` of the R runs in one process, against the N shards built one after another
   (`release build --shard K/N`) plus `release merge`: the overhead of sharding on one machine.
   Both use every core; both write the same bytes (checked: the SHA256SUMS files are compared).
2. `release merge` of releases of 1, 2, 4, ... R runs (each built as N shards), against the size
   of the release: time and MB/s of payload merged (the merge links the parts' files into the bag,
   merges the nuScenes tables, hashes every payload byte with SHA-256 and SHA-512 and writes the
   tar).
"""
import argparse
import pathlib
import shutil

from benchlib import du, parse_args, release_toml, run, timed




def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=4)
    ap.add_argument('--shards', type=int, default=4)
    a, work = parse_args(ap, 'irispath-shards-bench-', repeat=2)
    b = a.bin
    tomls = []
    for i in range(a.runs):
        d = work / 'runs' / f'r{i}'
        d.mkdir(parents=True, exist_ok=True)
        toml = d / 'run.run.toml'
        if not toml.exists():
            cmd = [b, 'synth', d / 'run.bag', '--format', 'ros1', '--seconds', a.seconds,
                   '--rgb-size', a.rgb_size, '--seed', i + 1]
            run(cmd + (['--night'] if i % 2 else []))
            text = toml.read_text().replace('id = "synth-', f'id = "r{i}-synth-', 1)
            toml.write_text(text)
        tomls.append(f'runs/r{i}/run.run.toml')

    def release(n_runs):
        path = work / f'release-{n_runs}.toml'
        path.write_text(release_toml('bench-shards', tomls[:n_runs]))
        return path

    def fresh(*paths):
        for p in paths:
            shutil.rmtree(p, ignore_errors=True)

    rec_bytes = du(work / 'runs')
    full = release(a.runs)
    one, parts_dir, merged = work / 'one', work / 'parts', work / 'merged'
    n = a.shards
    parts = [parts_dir / f'shard-{k}' for k in range(n)]

    def one_process():
        fresh(one)
        run([b, 'release', 'build', full, '-o', one])

    def build_shards():
        fresh(parts_dir)
        for k in range(n):
            run([b, 'release', 'build', full, '--shard', f'{k}/{n}', '-o', parts[k]])

    def merge():
        fresh(merged)
        run([b, 'release', 'merge', *parts, '-o', merged])

    # Interleaved: one process, shards, merge; best of --repeat each.
    t_one, t_shards, t_merge = [], [], []
    for _ in range(a.repeat):
        t_one.append(timed(one_process, 1))
        t_shards.append(timed(build_shards, 1))
        t_merge.append(timed(merge, 1))
    best = lambda xs: (min(x[0] for x in xs), min(x[1] for x in xs))
    (w1, c1), (ws, cs), (wm, cm) = best(t_one), best(t_shards), best(t_merge)
    same = (one / 'SHA256SUMS').read_bytes() == (merged / 'SHA256SUMS').read_bytes()
    payload = du(one) - (one / 'SHA256SUMS').stat().st_size
    print(f'{a.runs} runs of {a.seconds} s at {a.rgb_size}, {rec_bytes / 1e6:.1f} MB of recordings; '
          f'release {payload / 1e6:.1f} MB (bag + archive); {n} shards')
    print(f'| one process `release build` | {w1:.2f} s wall, {c1:.2f} s CPU |')
    print(f'| {n} shards one after another | {ws:.2f} s wall, {cs:.2f} s CPU |')
    print(f'| `release merge` of the {n} parts | {wm:.2f} s wall, {cm:.2f} s CPU |')
    print(f'| shards + merge vs one process | wall {(ws + wm) / w1:.2f}x, CPU {(cs + cm) / c1:.2f}x |')
    print(f'| merged archives identical to the one-process build | {"yes" if same else "NO"} |')

    print('\n| runs in the release | payload MB | merge wall | merge CPU | MB/s merged |')
    print('|---:|---:|---:|---:|---:|')
    k = 1
    sizes = []
    while k <= a.runs:
        sizes.append(k)
        k *= 2
    if sizes[-1] != a.runs:
        sizes.append(a.runs)
    for r in sizes:
        rel = release(r)
        pd = work / f'parts-{r}'
        fresh(pd)
        ps = [pd / f'shard-{j}' for j in range(n)]
        for j in range(n):
            run([b, 'release', 'build', rel, '--shard', f'{j}/{n}', '-o', ps[j]])
        out = work / f'merged-{r}'

        def m():
            fresh(out)
            run([b, 'release', 'merge', *ps, '-o', out])

        w, c = timed(m, a.repeat)
        bag = next(p for p in out.iterdir() if p.is_dir())
        mb = du(bag / 'data') / 1e6
        print(f'| {r} | {mb:.1f} | {w:.2f} s | {c:.2f} s | {mb / w:.0f} |')
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == '__main__':
    main()
