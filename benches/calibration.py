"""The accuracy campaign of `irispath calibrate` (issue 11): seeded lab scenes, each camera
perturbed by --perturb-deg / --perturb-cm in /tf_static, calibrated against the Mid360; the
errors against the truth sidecar, their distributions, the sigma coverage and the time.

    python3 benches/calibration.py --scenes 20 [--rgb-size 1024x768] [--bin target/release/irispath]
        [--keep DIR [--reuse]]

--reuse (with --keep) calibrates the scenes already synthesised in DIR again instead of
writing them anew (the scenes are deterministic per seed); each scene's --json goes to
DIR/labN.calib.json, its stderr (IRISPATH_LOG=irispath_calibrate=debug for the candidate
basins) to DIR/labN.log.
"""
import argparse
import json
import statistics
import subprocess
import time

import numpy as np

from benchlib import parse_args


def error(est, true):
    """Translation (m), rotation (deg) and the per-axis error vector (camera axes: dt, dw) of
    est against true, both x_cam = T x_lidar."""
    d = np.array(est) @ np.linalg.inv(np.array(true))
    r = d[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2
    w = np.degrees(np.arcsin(np.clip(np.linalg.norm(w), 0, 1))) * (w / max(np.linalg.norm(w), 1e-15))
    return float(np.linalg.norm(d[:3, 3])), float(angle), d[:3, 3], w


def quantiles(xs):
    xs = sorted(xs)
    q = lambda p: xs[min(len(xs) - 1, int(round(p * (len(xs) - 1))))]
    return f"median {statistics.median(xs):.3f}, p90 {q(0.9):.3f}, max {xs[-1]:.3f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--scenes', type=int, default=20)
    ap.add_argument('--first-seed', type=int, default=1)
    ap.add_argument('--perturb-deg', type=float, default=3.0)
    ap.add_argument('--perturb-cm', type=float, default=10.0)
    ap.add_argument('--reuse', action='store_true',
                    help='calibrate the scenes kept in --keep again instead of synthesising them')
    a, work = parse_args(ap, 'irispath-calib-', 1)
    rows = {'rgb': [], 'ir': [], 'rgb_ir': []}
    covered = {'rgb': 0, 'ir': 0}
    times = []
    for seed in range(a.first_seed, a.first_seed + a.scenes):
        run = work / f'lab{seed}.mcap'
        kept = a.reuse and (work / f'lab{seed}.run.toml').exists() and \
            (work / f'lab{seed}.truth.json').exists()
        if not kept:
            subprocess.run([a.bin, 'synth', run, '--scene', 'lab', '--seed', str(seed),
                            '--rgb-size', a.rgb_size, '--seconds', str(a.seconds),
                            '--perturb-deg', str(a.perturb_deg), '--perturb-cm', str(a.perturb_cm)],
                           check=True, stdout=subprocess.DEVNULL)
        truth = json.loads((work / f'lab{seed}.truth.json').read_text())
        t0 = time.perf_counter()
        out = subprocess.run([a.bin, 'calibrate', work / f'lab{seed}.run.toml', '--pair', 'ir:mid360',
                              '--pair', 'rgb:mid360', '--pair', 'rgb:ir', '-o', work / f'lab{seed}.calib.yaml',
                              '--json'], check=True, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        (work / f'lab{seed}.calib.json').write_text(out.stdout)
        (work / f'lab{seed}.log').write_text(out.stderr)
        doc = json.loads(out.stdout)
        line = [f'seed {seed:3d}']
        for p in doc['pairs']:
            cam = p['camera']
            t, r, dt, dw = error(p['T'], truth[f'{cam}_from_mid360'])
            rows[cam].append((t, r))
            inside = all(abs(dt[i]) <= 3 * p['sigma_t_m'][i] for i in range(3)) and \
                all(abs(dw[i]) <= 3 * p['sigma_r_deg'][i] for i in range(3))
            covered[cam] += inside
            line.append(f'{cam} {t * 100:5.2f} cm {r:5.3f} deg{"" if inside else " (outside 3 sigma)"}')
        t, r, _, _ = error(doc['T_rgb_ir'], truth['rgb_from_ir'])
        rows['rgb_ir'].append((t, r))
        line.append(f'rgb_ir {t * 100:5.2f} cm {r:5.3f} deg  {times[-1]:.1f} s')
        print('  '.join(line), flush=True)
    n = a.scenes
    print(f'\n{n} scenes, perturbation {a.perturb_deg} deg / {a.perturb_cm} cm, RGB {a.rgb_size}')
    for key, rs in rows.items():
        within = sum(1 for t, r in rs if t <= 0.02 and r <= 0.5)
        print(f'{key:7s} translation cm: {quantiles([t * 100 for t, _ in rs])}')
        print(f'{"":7s} rotation deg:   {quantiles([r for _, r in rs])}')
        print(f'{"":7s} within 2 cm and 0.5 deg: {within}/{n}'
              + (f'; truth within 3 sigma on every axis: {covered[key]}/{n}' if key in covered else ''))
    print(f'time per scene (3 pairs): {quantiles(times)} s')


if __name__ == '__main__':
    main()
