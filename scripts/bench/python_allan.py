#!/usr/bin/env python3
"""`fogkit.allan` (the Python package) against allantools, in-process, and
against the same library call timed from Rust (the binding's overhead);
peak memory with and without a copy of the input. BENCHMARKS.md "Python (#11)".

Usage (with the package installed, e.g. by scripts/test.sh into target/py-venv):
  target/py-venv/bin/python scripts/bench/python_allan.py [--samples 10000000]
      [--repeat 5] [--peer-repeat 3] [--workdir bench-data]

The Rust timing is `cargo run --release -p fogkit --example allan_time` on
the same file (built here if missing).
"""
import argparse
import os
import resource
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def median_time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), ts


MEM = r"""
import sys, resource, tracemalloc, numpy as np, fogkit
x = np.fromfile(sys.argv[1], dtype="<f8")
if sys.argv[2] == "f32":
    x = x.astype(np.float32)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
fogkit.allan(x, 100.0)
traced = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(before, after, traced)
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--peer-repeat", type=int, default=3)
    ap.add_argument("--workdir", default="bench-data")
    a = ap.parse_args()
    import allantools
    import fogkit

    os.makedirs(a.workdir, exist_ok=True)
    path = os.path.join(a.workdir, f"allan_{a.samples}.f64")
    rng = np.random.default_rng(20261215)
    x = rng.normal(size=a.samples) + 1e-3 * np.cumsum(rng.normal(size=a.samples))
    x.astype("<f8").tofile(path)
    fs = 100.0
    print(f"{a.samples} samples, {fs} Hz, oadev, octave taus; fogkit {fogkit.__version__}, "
          f"numpy {np.__version__}, allantools {allantools.__version__}")

    # the Rust timing of the same library call
    exe = os.path.join(ROOT, "target", "release", "examples", "allan_time")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "fogkit", "--example", "allan_time"],
                   cwd=ROOT, check=True)
    r = subprocess.run([exe, path, str(fs), str(a.repeat)], capture_output=True, text=True, check=True)
    print("rust:", r.stdout.strip())
    rust_med = float(r.stdout.split("median ")[1].split()[0])

    fogkit.allan(x, fs)  # warm-up (page faults of the allocator, thread pool)
    fk_med, fk_ts = median_time(lambda: fogkit.allan(x, fs), a.repeat)
    print(f"fogkit.allan: median {fk_med:.4f} s  runs {[round(t, 4) for t in fk_ts]}")
    peer_med, peer_ts = median_time(
        lambda: allantools.oadev(x, rate=fs, data_type="freq", taus="octave"), a.peer_repeat)
    print(f"allantools.oadev: median {peer_med:.3f} s  runs {[round(t, 3) for t in peer_ts]}")
    # the same numbers (allantools stops one octave earlier or not)
    c = fogkit.allan(x, fs)
    t, d, _, _ = allantools.oadev(x, rate=fs, data_type="freq", taus="octave")
    k = min(len(d), len(c["dev"]))
    print(f"max relative difference over {k} taus: {np.max(np.abs(c['dev'][:k] / d[:k] - 1)):.2e}")
    print(f"ratio allantools / fogkit.allan: {peer_med / fk_med:.1f}x (target >= 20x)")
    print(f"binding overhead: (python - rust) / rust = {100 * (fk_med / rust_med - 1):+.1f} % "
          f"(target <= 5 %)")

    for kind in ("f64", "f32"):
        out = subprocess.run([sys.executable, "-c", MEM, path, kind], capture_output=True,
                             text=True, check=True).stdout.split()
        before, after, traced = (int(v) for v in out)
        print(f"memory, {kind} input: peak RSS {before / 1024:.0f} MB with the record loaded, "
              f"{after / 1024:.0f} MB after fogkit.allan (+{(after - before) / 1024:.0f} MB); "
              f"numpy/Python allocations during the call {traced / 1e6:.1f} MB "
              f"(record {a.samples * 8 / 1e6:.0f} MB as f64)")


if __name__ == "__main__":
    main()
