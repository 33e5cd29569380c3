"""Benchmark of `irispath validate release` on a tar of a few GB, side by side with
`sha256sum` of the same bytes (one core) and `bagit.py --validate --processes 2` of the bag.

    cargo build --release -p irispath-cli
    target/peers/venv/bin/python benches/validate_release.py [--gb 2] [--keep DIR] [--bin PATH]

The bag (random payload files, bagit-python with sha256 + sha512, a minimal croissant.json) is
made once in DIR and tarred with Python's tarfile (pax). Page cache warm for every side (each
reads its input once untimed first); best of 3 runs each.
"""
import argparse
import hashlib
import json
import os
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
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        times.append(time.perf_counter() - t)
        if r.returncode not in ok:
            sys.exit(f"{cmd} failed ({r.returncode}): {r.stderr.decode()[-2000:]}")
    return min(times)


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
    a = ap.parse_args()
    dir = a.keep or tempfile.mkdtemp(prefix="validate-release-bench-")
    os.makedirs(dir, exist_ok=True)
    bag = make_bag(dir, a.gb)
    tar = make_tar(dir, bag)
    size = os.path.getsize(tar)
    cores = os.cpu_count()
    sha_ni = "sha_ni" in open("/proc/cpuinfo").read()
    bagit_py = os.path.join(os.path.dirname(sys.executable), "bagit.py")
    # Warm the page cache.
    subprocess.run(["cat", tar], stdout=subprocess.DEVNULL)
    ours = best([a.bin, "validate", "release", tar], a.runs)
    ours_fast = best([a.bin, "validate", "release", "--fast", tar], a.runs)
    rss_kb = peak_rss_kb([a.bin, "validate", "release", tar])
    sha = best(["taskset", "-c", "0", "sha256sum", tar], a.runs)
    peer = best([sys.executable, bagit_py, "--validate", "--processes", "2", bag], a.runs)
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
        "bagit_py_processes2_s": round(peer, 3),
        "ratio_vs_sha256sum_x_cores": round((mb / ours) / (mb / sha * cores), 3),
        "speedup_vs_bagit_py": round(peer / ours, 2),
    }
    print(json.dumps(result, indent=1))
    if not a.keep:
        shutil.rmtree(dir)


if __name__ == "__main__":
    main()
