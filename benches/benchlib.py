"""What the release benchmarks share: running a command quietly, timing it (wall and the CPU of
the child processes), and the bytes under a folder."""
import pathlib
import resource
import subprocess
import time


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
