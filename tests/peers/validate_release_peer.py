"""An independent producer and judge of release bags for tests/tests/validate_release.rs.

make SRC BAG NAME      copy SRC (a convert output: nuscenes/, kitti-raw/, kitti-odometry/) into
                       BAG/data/, add a Hive-partitioned labels table (pyarrow), make a BagIt bag
                       with bagit-python (sha256 + sha512), then write croissant.json and
                       release.json and regenerate the tag manifests.
tar BAG OUT [zstd]     a pax tar (sorted entries, one top folder = the bag's name), optionally zstd.
evil TAR OUT CASE      the tar with one hostile entry added: traversal, symlink, hardlink, device,
                       fifo, duplicate.
bomb OUT CASE          pre-info: 300 MiB of zeros before bag-info.txt; post-oxum: a bag whose
                       Payload-Oxum is tiny followed by 100 MiB of zeros; window: a zstd frame
                       with a 256 MiB window. All zstd.
info BAG LABEL VALUE.. sets bag-info labels with bagit-python (tag manifests regenerated).
validate BAG           bagit-python's verdict: prints valid or invalid.
junit FILE             junitparser's failure count of a JUnit XML file.
"""
import hashlib
import io
import json
import os
import shutil
import sys
import tarfile

MTIME = 1765843200  # 2025-12-16 00:00 UTC


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def make(src, bag, name):
    import bagit
    import pyarrow as pa
    import pyarrow.parquet as pq

    os.makedirs(bag)
    for layout in ("nuscenes", "kitti-raw", "kitti-odometry"):
        if os.path.isdir(os.path.join(src, layout)):
            shutil.copytree(os.path.join(src, layout), os.path.join(bag, layout))
    part = os.path.join(bag, "labels", "run_id=r1")
    os.makedirs(part)
    table = pa.table({"run_id": ["r1", "r1"], "stamp_ns": [1, 2], "cost": [0.5, 0.25]})
    pq.write_table(table, os.path.join(part, "part-0.parquet"))
    os.makedirs(os.path.join(bag, "runs", "r1"))
    with open(os.path.join(bag, "runs", "r1", "run.json"), "w") as f:
        json.dump({"run_id": "r1"}, f)
    b = bagit.make_bag(
        bag,
        {
            "Source-Organization": "Test Lab",
            "External-Identifier": name,
            "Bagging-Date": "2026-12-16",
        },
        checksums=["sha256", "sha512"],
    )
    with open(os.path.join(bag, "release.json"), "w") as f:
        json.dump({"tool": "validate_release_peer.py", "runs": {"r1": {}}}, f)
    labels = "data/labels/run_id=r1/part-0.parquet"
    croissant = {
        "@context": {
            "@language": "en",
            "@vocab": "https://schema.org/",
            "cr": "http://mlcommons.org/croissant/",
            "sc": "https://schema.org/",
            "dct": "http://purl.org/dc/terms/",
        },
        "@type": "sc:Dataset",
        "conformsTo": "http://mlcommons.org/croissant/1.1",
        "name": name,
        "description": "test release",
        "license": "CC-BY-4.0",
        "url": "https://example.org/irispath",
        "creator": [{"@type": "sc:Person", "name": "A. Maintainer"}],
        "datePublished": "2026-12-16",
        "distribution": [
            {
                "@type": "cr:FileObject",
                "@id": "release.json",
                "contentUrl": "release.json",
                "encodingFormat": "application/json",
                "sha256": sha256(os.path.join(bag, "release.json")),
            },
            {
                "@type": "cr:FileObject",
                "@id": "labels-r1",
                "contentUrl": labels,
                "encodingFormat": "application/x-parquet",
                "sha256": sha256(os.path.join(bag, labels)),
            },
            {
                "@type": "cr:FileSet",
                "@id": "labels",
                "includes": "data/labels/*/*.parquet",
                "encodingFormat": "application/x-parquet",
            },
        ],
        "recordSet": [
            {
                "@type": "cr:RecordSet",
                "@id": "labels",
                "field": [
                    {
                        "@type": "cr:Field",
                        "@id": f"labels/{c}",
                        "source": {"fileSet": {"@id": "labels"}, "extract": {"column": c}},
                    }
                    for c in ("run_id", "stamp_ns", "cost")
                ],
            }
        ],
    }
    with open(os.path.join(bag, "croissant.json"), "w") as f:
        json.dump(croissant, f, indent=1)
    b.save(manifests=False)


def add_tree(tf, bag):
    top = os.path.basename(os.path.normpath(bag))
    paths = []
    for dirpath, dirnames, filenames in os.walk(bag):
        for n in dirnames + filenames:
            paths.append(os.path.relpath(os.path.join(dirpath, n), bag))
    info = tf.gettarinfo(bag, top)
    normalise(info)
    tf.addfile(info)
    for rel in sorted(paths, key=lambda p: p.encode()):
        full = os.path.join(bag, rel)
        info = tf.gettarinfo(full, f"{top}/{rel}")
        normalise(info)
        if info.isfile():
            with open(full, "rb") as f:
                tf.addfile(info, f)
        else:
            tf.addfile(info)


def normalise(info):
    info.mtime = MTIME
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    info.mode = 0o755 if info.isdir() else 0o644


def zstd_file(path, level=3, window_log=None):
    import zstandard

    params = (
        zstandard.ZstdCompressionParameters.from_level(level, window_log=window_log)
        if window_log
        else None
    )
    if params:
        return zstandard.ZstdCompressor(compression_params=params).stream_writer(
            open(path, "wb"), closefd=True
        )
    return zstandard.ZstdCompressor(level=level).stream_writer(open(path, "wb"), closefd=True)


def tar(bag, out, zstd=False):
    if zstd:
        with zstd_file(out) as raw:
            with tarfile.open(fileobj=raw, mode="w|", format=tarfile.PAX_FORMAT) as tf:
                add_tree(tf, bag)
    else:
        with tarfile.open(out, "w", format=tarfile.PAX_FORMAT) as tf:
            add_tree(tf, bag)


def evil(src, out, case):
    with tarfile.open(src) as tin, tarfile.open(out, "w", format=tarfile.PAX_FORMAT) as tout:
        members = tin.getmembers()
        top = members[0].name
        for m in members:
            tout.addfile(m, tin.extractfile(m) if m.isfile() else None)
        if case == "traversal":
            data = b"escaped\n"
            info = tarfile.TarInfo(f"{top}/../evil.txt")
            info.size = len(data)
            tout.addfile(info, io.BytesIO(data))
        elif case == "symlink":
            info = tarfile.TarInfo(f"{top}/data/link")
            info.type = tarfile.SYMTYPE
            info.linkname = "/etc/passwd"
            tout.addfile(info)
        elif case == "hardlink":
            info = tarfile.TarInfo(f"{top}/data/hard")
            info.type = tarfile.LNKTYPE
            info.linkname = f"{top}/bagit.txt"
            tout.addfile(info)
        elif case == "device":
            info = tarfile.TarInfo(f"{top}/data/null")
            info.type = tarfile.CHRTYPE
            info.devmajor, info.devminor = 1, 3
            tout.addfile(info)
        elif case == "fifo":
            info = tarfile.TarInfo(f"{top}/data/pipe")
            info.type = tarfile.FIFOTYPE
            tout.addfile(info)
        elif case == "duplicate":
            m = next(m for m in members if m.isfile() and m.name.endswith("run.json"))
            data = b'{"run_id": "other"}'
            info = tarfile.TarInfo(m.name)
            info.size = len(data)
            tout.addfile(info, io.BytesIO(data))
        else:
            raise SystemExit(f"unknown case {case}")


class Zeros(io.RawIOBase):
    def __init__(self, n):
        self.left = n

    def readable(self):
        return True

    def readinto(self, b):
        n = min(len(b), self.left)
        b[:n] = bytes(n)
        self.left -= n
        return n


def bomb(out, case):
    def entry(tf, name, data=None, size=None):
        info = tarfile.TarInfo(name)
        info.mtime = MTIME
        if data is not None:
            info.size = len(data)
            tf.addfile(info, io.BytesIO(data))
        elif size is not None:
            info.size = size
            tf.addfile(info, io.BufferedReader(Zeros(size), 1 << 20))
        else:
            info.type = tarfile.DIRTYPE
            tf.addfile(info)

    window = 28 if case == "window" else None
    with zstd_file(out, level=1, window_log=window) as raw:
        with tarfile.open(fileobj=raw, mode="w|", format=tarfile.PAX_FORMAT) as tf:
            entry(tf, "bomb")
            if case == "pre-info":
                entry(tf, "bomb/aaa.bin", size=300 << 20)
            entry(tf, "bomb/bag-info.txt", b"Payload-Oxum: 10.1\n")
            entry(tf, "bomb/bagit.txt", b"BagIt-Version: 1.0\nTag-File-Character-Encoding: UTF-8\n")
            if case == "post-oxum":
                entry(tf, "bomb/data/zeros.bin", size=100 << 20)
            else:
                entry(tf, "bomb/data/x.bin", b"0123456789")


def info(bag, *pairs):
    import bagit

    b = bagit.Bag(bag)
    for label, value in zip(pairs[::2], pairs[1::2]):
        b.info[label] = value
    b.save(manifests=False)


def validate(bag):
    import bagit

    try:
        bagit.Bag(bag).validate(processes=1)
        print("valid")
    except bagit.BagError as e:
        print("invalid")
        print(e, file=sys.stderr)


def junit(path):
    from junitparser import JUnitXml

    xml = JUnitXml.fromfile(path)
    failures = 0
    cases = 0
    for suite in xml:
        for case in suite:
            cases += 1
            failures += sum(1 for r in case.result if r.__class__.__name__ == "Failure")
    print(json.dumps({"failures": failures, "cases": cases, "suites": len(list(xml))}))


def main():
    cmd, *args = sys.argv[1:]
    if cmd == "make":
        make(*args)
    elif cmd == "tar":
        tar(args[0], args[1], zstd=len(args) > 2 and args[2] == "zstd")
    elif cmd == "evil":
        evil(*args)
    elif cmd == "bomb":
        bomb(*args)
    elif cmd == "info":
        info(*args)
    elif cmd == "validate":
        validate(*args)
    elif cmd == "junit":
        junit(*args)
    else:
        raise SystemExit(f"unknown command {cmd}")


if __name__ == "__main__":
    main()
