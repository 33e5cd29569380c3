"""Benchmark of `irispath validate release` on a tar of a few GB, side by side with
`sha256sum` of the same bytes (one core) and `bagit.py --validate --processes 2` of the bag.

    cargo build --release -p irispath-cli
    target/peers/venv/bin/python benches/validate_release.py [--gb 2] [--keep DIR] [--bin PATH]
        [--runs N] [--memory-runs 1,8 --run-seconds 10]

The bag (random payload files, bagit-python with sha256 + sha512, a minimal croissant.json) is
made once in DIR and tarred with Python's tarfile (pax). Page cache warm for every side (each
reads its input once untimed first); best of --runs runs each, wall and CPU (user + system).

--memory-runs: peak RSS of `validate release` on releases (`irispath release build`, tar) of
1 and N copies of one synthetic run (`irispath synth`, ids made distinct), beside the largest
table and the total of the tables, texts and Parquet files the release holds: memory must follow
the largest table, not the number of runs.
"""
import argparse
import hashlib
import json
import os
import resource
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
IRISPATH = os.path.join(ROOT, "target", "release", "irispath")
NAME = "bench-1.0.0"


def make_bag(dir, gb):
    import bagit

    bag = os.path.join(dir, NAME)
    if os.path.exists(os.path.join(bag, "bagit.txt")):
        return bag
    shutil.rmtree(bag, ignore_errors=True)
    os.makedirs(os.path.join(bag, "blobs"))
    total = int(gb * (1 << 30))
    size = 64 << 20
    block = os.urandom(1 << 20)
    i = 0
    while i * size < total:
        with open(os.path.join(bag, "blobs", f"blob-{i:04d}.dat"), "wb") as f:
            for k in range(size >> 20):
                # Distinct bytes per MiB so nothing compresses or dedups.
                f.write(hashlib.sha256(block + bytes([i % 256, k % 256])).digest() * (1 << 15))
        i += 1
    b = bagit.make_bag(bag, {"Source-Organization": "bench"}, checksums=["sha256", "sha512"], processes=2)
    release = os.path.join(bag, "release.json")
    with open(release, "w") as f:
        json.dump({"tool": "bench"}, f)
    digest = hashlib.sha256(open(release, "rb").read()).hexdigest()
    card = {
        "@context": {"@vocab": "https://schema.org/", "sc": "https://schema.org/", "cr": "http://mlcommons.org/croissant/"},
        "@type": "sc:Dataset",
        "conformsTo": "http://mlcommons.org/croissant/1.1",
        "name": NAME,
        "description": "benchmark",
        "license": "CC0-1.0",
        "url": "https://example.org",
        "creator": [{"@type": "sc:Person", "name": "bench"}],
        "datePublished": "2026-12-16",
        "distribution": [
            {"@type": "cr:FileObject", "@id": "release.json", "contentUrl": "release.json",
             "encodingFormat": "application/json", "sha256": digest}
        ],
    }
    with open(os.path.join(bag, "croissant.json"), "w") as f:
        json.dump(card, f)
    b.save(manifests=False)
    return bag


def make_tar(dir, bag):
    out = os.path.join(dir, NAME + ".tar")
    if os.path.exists(out):
        return out
    with tarfile.open(out + ".part", "w", format=tarfile.PAX_FORMAT) as tf:
        tf.add(bag, NAME, filter=lambda i: (setattr(i, "mtime", 0), i)[1])
    os.rename(out + ".part", out)
    return out


def best(cmd, runs=3, ok=(0,)):
    """Best wall time and best CPU time (user + system) of `runs` runs of cmd."""
    times, cpus = [], []
    for _ in range(runs):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        times.append(time.perf_counter() - t)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
        if r.returncode not in ok:
            sys.exit(f"{cmd} failed ({r.returncode}): {r.stderr.decode()[-2000:]}")
    return min(times), min(cpus)


RELEASE_TOML = """runs = [{runs}]
[release]
name = "mem{n}"
version = "1.0.0"
description = "memory benchmark"
license = "CC-BY-4.0"
url = "https://example.org/bench"
creators = [{{ name = "bench", affiliation = "bench" }}]
date_published = 2026-12-16
[layouts]
include = [{layouts}]
[archive]
compression = "none"
"""


def memory(a, dir, counts):
    """Peak RSS of validate release on releases of 1 and N runs."""
    base = os.path.join(dir, f"mem-runs-{a.run_seconds:g}", "r0")
    os.makedirs(base, exist_ok=True)
    if not os.path.exists(os.path.join(base, "run.bag")):
        subprocess.run([a.bin, "synth", os.path.join(base, "run.bag"), "--format", "ros1",
                        "--seconds", str(a.run_seconds), "--rgb-size", "64x48"], check=True,
                       stdout=subprocess.DEVNULL)
    toml = open(os.path.join(base, "run.run.toml")).read()
    rows = []
    layouts = ", ".join(f'"{l}"' for l in a.memory_layouts.split(","))
    tag = hashlib.sha256(f"{a.run_seconds} {layouts}".encode()).hexdigest()[:8]
    for n in counts:
        manifests = []
        for k in range(n):
            d = os.path.join(os.path.dirname(base), f"r{k}")
            os.makedirs(d, exist_ok=True)
            if k:
                if not os.path.exists(os.path.join(d, "run.bag")):
                    os.link(os.path.join(base, "run.bag"), os.path.join(d, "run.bag"))
                with open(os.path.join(d, "run.run.toml"), "w") as f:
                    f.write(toml.replace('id = "synth-day"', f'id = "synth-day-{k}"'))
            manifests.append(f'"{os.path.relpath(d, dir)}/run.run.toml"')
        rel = os.path.join(dir, f"mem{n}-{tag}.toml")
        with open(rel, "w") as f:
            f.write(RELEASE_TOML.format(runs=", ".join(manifests), n=n, layouts=layouts))
        dist = os.path.join(dir, f"mem-dist-{n}-{tag}")
        tar = os.path.join(dist, f"mem{n}-1.0.0.tar")
        if not os.path.exists(tar):
            shutil.rmtree(dist, ignore_errors=True)
            subprocess.run([a.bin, "release", "build", rel, "-o", dist], check=True, stdout=subprocess.DEVNULL)
        bag = os.path.join(dist, f"mem{n}-1.0.0", "data")
        tables = []
        for root, _, files in os.walk(bag):
            for name in files:
                if name.endswith((".json", ".txt", ".parquet")):
                    tables.append(os.path.getsize(os.path.join(root, name)))
        subprocess.run(["cat", tar], stdout=subprocess.DEVNULL)
        rss = peak_rss_kb([a.bin, "validate", "release", tar])
        wall, cpu = best([a.bin, "validate", "release", tar], 1)
        rows.append({
            "runs": n,
            "layouts": a.memory_layouts,
            "tar_MB": round(os.path.getsize(tar) / 1e6, 1),
            "tables_files": len(tables),
            "tables_total_MB": round(sum(tables) / 1e6, 2),
            "largest_table_MB": round(max(tables) / 1e6, 2),
            "manifests_MB": round(sum(os.path.getsize(os.path.join(os.path.dirname(bag), m))
                                      for m in ("manifest-sha256.txt", "manifest-sha512.txt")) / 1e6, 1),
            "payload_files": sum(1 for _ in open(os.path.join(os.path.dirname(bag), "manifest-sha256.txt"))),
            "validate_release_peak_rss_MB": round(rss / 1024, 1),
            "validate_release_s": round(wall, 2),
        })
    return rows


def peak_rss_kb(cmd):
    """Peak resident memory of one run of cmd (ru_maxrss of a fresh child Python)."""
    code = (
        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL);"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"
    )
    out = subprocess.run([sys.executable, "-c", code, *cmd], capture_output=True, text=True)
    return int(out.stdout.strip() or 0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gb", type=float, default=2.0)
    ap.add_argument("--keep", default=None)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--bin", default=IRISPATH, help="the irispath binary (default: the release build)")
    ap.add_argument("--memory-runs", default=None, help="e.g. 1,8: the memory rows only")
    ap.add_argument("--run-seconds", type=float, default=10.0, help="length of the run of --memory-runs")
    ap.add_argument("--memory-layouts", default="kitti-raw,kitti-odometry,nuscenes,pairs,labels",
                    help="the layouts of the --memory-runs releases")
    a = ap.parse_args()
    dir = a.keep or tempfile.mkdtemp(prefix="validate-release-bench-")
    os.makedirs(dir, exist_ok=True)
    if a.memory_runs:
        counts = [int(c) for c in a.memory_runs.split(",")]
        print(json.dumps(memory(a, dir, counts), indent=1))
        if not a.keep:
            shutil.rmtree(dir)
        return
    bag = make_bag(dir, a.gb)
    tar = make_tar(dir, bag)
    size = os.path.getsize(tar)
    cores = os.cpu_count()
    sha_ni = "sha_ni" in open("/proc/cpuinfo").read()
    bagit_py = os.path.join(os.path.dirname(sys.executable), "bagit.py")
    # Warm the page cache.
    subprocess.run(["cat", tar], stdout=subprocess.DEVNULL)
    # Interleaved: each round runs every side once, so that a change in the machine's load
    # affects every side alike; the best of the rounds is kept per side.
    sides = {
        "ours": [a.bin, "validate", "release", tar],
        "fast": [a.bin, "validate", "release", "--fast", tar],
        "sha": ["taskset", "-c", "0", "sha256sum", tar],
        "peer": [sys.executable, bagit_py, "--validate", "--processes", "2", bag],
    }
    got = {k: [] for k in sides}
    for _ in range(a.runs):
        for k, cmd in sides.items():
            got[k].append(best(cmd, 1))
    pick = {k: (min(w for w, _ in v), min(c for _, c in v)) for k, v in got.items()}
    (ours, ours_cpu), (ours_fast, _) = pick["ours"], pick["fast"]
    (sha, _), (peer, peer_cpu) = pick["sha"], pick["peer"]
    rss_kb = peak_rss_kb([a.bin, "validate", "release", tar])
    mb = size / 1e6
    result = {
        "tar_bytes": size,
        "cores": cores,
        "sha_ni": sha_ni,
        "validate_release_s": round(ours, 3),
        "validate_release_MBps": round(mb / ours, 1),
        "validate_release_fast_s": round(ours_fast, 3),
        "validate_release_peak_rss_MB": round(rss_kb / 1024, 1),
        "sha256sum_1core_s": round(sha, 3),
        "sha256sum_1core_MBps": round(mb / sha, 1),
        "validate_release_cpu_s": round(ours_cpu, 3),
        "bagit_py_processes2_s": round(peer, 3),
        "bagit_py_processes2_cpu_s": round(peer_cpu, 3),
        "cpu_ratio_vs_bagit_py": round(ours_cpu / peer_cpu, 3),
        "load_average_1min_at_end": round(os.getloadavg()[0], 2),
        "ratio_vs_sha256sum_x_cores": round((mb / ours) / (mb / sha * cores), 3),
        "speedup_vs_bagit_py": round(peer / ours, 2),
    }
    print(json.dumps(result, indent=1))
    if not a.keep:
        shutil.rmtree(dir)


if __name__ == "__main__":
    main()
