"""What the release benchmarks share: running a command quietly, timing it (wall and the CPU of
the child processes), and the bytes under a folder."""
import pathlib
import resource
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def run(cmd, **kw):
    subprocess.run([str(c) for c in cmd], check=True, stdout=subprocess.DEVNULL, **kw)


def timed(fn, repeat):
    """Best wall time and best CPU time (user + system of the child processes) of `repeat` runs."""
    best, best_cpu = None, None
    for _ in range(repeat):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        best = dt if best is None else min(best, dt)
        best_cpu = cpu if best_cpu is None else min(best_cpu, cpu)
    return best, best_cpu


def du(path):
    return sum(f.stat().st_size for f in pathlib.Path(path).rglob('*') if f.is_file())


def parse_args(ap, prefix, repeat):
    """Adds the options every release benchmark has (run length, image size, repeats, binary,
    work folder), parses them and makes the work folder (a temporary one named `prefix` unless
    --keep names one)."""
    ap.add_argument('--seconds', type=float, default=4.0)
    ap.add_argument('--rgb-size', default='1024x768')
    ap.add_argument('--repeat', type=int, default=repeat)
    ap.add_argument('--bin', default=str(ROOT / 'target' / 'release' / 'irispath'))
    ap.add_argument('--keep', help='work folder to keep (default: a temporary one)')
    a = ap.parse_args()
    work = pathlib.Path(a.keep) if a.keep else pathlib.Path(tempfile.mkdtemp(prefix=prefix))
    work.mkdir(parents=True, exist_ok=True)
    return a, work


def release_toml(name, runs, archive=''):
    """A benchmark release.toml over `runs` (run.toml paths relative to it), `archive` the
    body of its [archive] table."""
    listed = ', '.join(f'"{r}"' for r in runs)
    text = (f'runs = [{listed}]\n[release]\nname = "{name}"\nversion = "1.0.0"\n'
            'description = "benchmark release"\nlicense = "CC-BY-4.0"\n'
            'url = "https://example.org/bench"\n'
            'creators = [{ name = "bench", affiliation = "bench" }]\n'
            'date_published = 2026-12-16\n')
    return text + (f'[archive]\n{archive}' if archive else '')
