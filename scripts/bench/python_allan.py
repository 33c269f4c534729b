#!/usr/bin/env python3
"""`fogkit.allan` (the Python package) against allantools, in-process, and
against the same library call timed from Rust (the binding's overhead);
peak memory with and without a copy of the input. BENCHMARKS.md "Python (#11)".

Usage (with the package installed, e.g. by scripts/test.sh into target/py-venv):
  target/py-venv/bin/python scripts/bench/python_allan.py [--samples 10000000]
      [--repeat 5] [--peer-repeat 3] [--rounds 3] [--paired-rounds 7] [--workdir bench-data]
      [--record walk|white]

The Rust timing is `cargo run --release -p fogkit --example allan_time` on
the same file (built here if missing). The paired rounds time one
allantools call and then fogkit.allan's calls in each round, the ratio
within the round (the host's speed drifts between rounds). `--callgrind` also counts the
instructions of one call (valgrind's callgrind, on one thread: a count that
the machine's load does not change), from Python and from Rust, each as the
difference between a process that makes the call and one that does not.
"""
import argparse
import os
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


CALL = r"""
import sys, numpy as np, fogkit
x = np.fromfile(sys.argv[1], dtype="<f8")
if sys.argv[2] != "skip":
    fogkit.allan(x, 100.0, ci=None if sys.argv[2] == "none" else 0.683)
"""


def instructions(cmd):
    """Instructions executed by cmd under callgrind, on one rayon thread."""
    out = os.path.join("/tmp", f"fogkit-cg-{os.getpid()}.out")
    r = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", *cmd],
                       capture_output=True, text=True, env=dict(os.environ, RAYON_NUM_THREADS="1"))
    os.unlink(out)
    line = [l for l in r.stderr.splitlines() if "Collected" in l or "I   refs" in l][-1]
    return int(line.split()[-1].replace(",", ""))


MEM = r"""
import sys, tracemalloc, numpy as np, fogkit
def kb(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1])
x = np.fromfile(sys.argv[1], dtype="<f8")
if sys.argv[2] == "f32":
    x = x.astype(np.float32)
before = kb("VmRSS:")
open("/proc/self/clear_refs", "w").write("5")  # reset the peak (VmHWM) to the current RSS
tracemalloc.start()
fogkit.allan(x, 100.0, ci=None if sys.argv[3] == "none" else 0.683)
traced = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
print(before, kb("VmHWM:"), traced)
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--peer-repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3,
                    help="alternate Rust and Python this many times (median of the rounds' medians)")
    ap.add_argument("--paired-rounds", type=int, default=7,
                    help="rounds of one allantools call right before fogkit.allan's --repeat calls "
                         "(each ratio from one moment of the machine; median of the rounds' ratios)")
    ap.add_argument("--workdir", default="bench-data")
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--record", choices=("walk", "white"), default="walk",
                    help="walk: white FM plus random-walk FM (the targets' record); white: a bias "
                         "and white FM only (noise id then finds flicker PM at the longest taus)")
    a = ap.parse_args()
    import allantools
    import fogkit

    os.makedirs(a.workdir, exist_ok=True)
    path = os.path.join(a.workdir, f"allan_{a.record}_{a.samples}.f64")
    rng = np.random.default_rng(20261215)
    if a.record == "walk":
        x = rng.normal(size=a.samples) + 1e-3 * np.cumsum(rng.normal(size=a.samples))
    else:
        # a gyro's rate dominated by angle random walk: a bias and white FM
        x = 0.5 + 0.01 * rng.standard_normal(a.samples)
    x.astype("<f8").tofile(path)
    fs = 100.0
    print(f"{a.samples} samples ({a.record} record), {fs} Hz, oadev, octave taus; fogkit {fogkit.__version__}, "
          f"numpy {np.__version__}, allantools {allantools.__version__}")

    exe = os.path.join(ROOT, "target", "release", "examples", "allan_time")
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "fogkit", "--example", "allan_time"],
                   cwd=ROOT, check=True)
    fogkit.allan(x, fs)  # warm-up (the allocator, the thread pool)
    peer_med, peer_ts = median_time(
        lambda: allantools.oadev(x, rate=fs, data_type="freq", taus="octave"), a.peer_repeat)
    print(f"allantools.oadev: median {peer_med:.3f} s  runs {[round(t, 3) for t in peer_ts]}")
    t, d, _, _ = allantools.oadev(x, rate=fs, data_type="freq", taus="octave")
    for label, ci, mode in (("default (noise id, bounds)", 0.683, "bounds"), ("ci=None (deviation only)", None, "dev-only")):
        # the same library call from Rust, then from Python, alternately
        rust_meds, fk_meds, rust_cpu = [], [], []
        for _ in range(a.rounds):
            r = subprocess.run([exe, path, str(fs), str(a.repeat), mode], capture_output=True,
                               text=True, check=True)
            rust_meds.append(float(r.stdout.split("median ")[1].split()[0]))
            rust_cpu.append(float(r.stdout.split("cpu_median ")[1].split()[0]))
            fk_meds.append(median_time(lambda: fogkit.allan(x, fs, ci=ci), a.repeat)[0])
        rust_med, fk_med = statistics.median(rust_meds), statistics.median(fk_meds)
        c = fogkit.allan(x, fs, ci=ci)
        k = min(len(d), len(c["dev"]))
        print(f"fogkit.allan {label}: median {fk_med:.4f} s (rounds {[round(v, 4) for v in fk_meds]}); "
              f"the same call from Rust: median {rust_med:.4f} s (rounds {[round(v, 4) for v in rust_meds]}; "
              f"peak RSS {int(r.stdout.split('peak_rss_kb ')[1].split()[0]) / 1024:.0f} MB; "
              f"CPU time of a call, all threads: median {statistics.median(rust_cpu):.4f} s)")
        print(f"  ratio allantools / fogkit.allan: {peer_med / fk_med:.1f}x (target >= 20x); "
              f"binding overhead (python - rust) / rust = {100 * (fk_med / rust_med - 1):+.1f} % "
              f"(target <= 5 %); max |dev/allantools - 1| over {k} taus "
              f"{np.max(np.abs(c['dev'][:k] / d[:k] - 1)):.1e}")

    # Paired rounds: the host's speed drifts by tens of percent over a
    # minute (BENCHMARKS.md), and allantools and fogkit drift with it, so
    # each round takes one allantools call and fogkit.allan's calls right
    # after it, and the ratio is taken within the round.
    paired = {"default": [], "ci=None": []}
    for _ in range(a.paired_rounds):
        t0 = time.perf_counter()
        allantools.oadev(x, rate=fs, data_type="freq", taus="octave")
        peer_t = time.perf_counter() - t0
        for label, ci in (("default", 0.683), ("ci=None", None)):
            paired[label].append(peer_t / median_time(lambda: fogkit.allan(x, fs, ci=ci), a.repeat)[0])
    for label, rs in paired.items():
        print(f"paired rounds, {label}: ratio allantools / fogkit.allan median {statistics.median(rs):.1f}x "
              f"(target >= 20x; rounds {[round(v, 1) for v in rs]}, min {min(rs):.1f}x)")

    if a.callgrind:
        for label, mode, ci in (("default", "bounds", "default"), ("ci=None", "dev-only", "none")):
            py = (instructions([sys.executable, "-c", CALL, path, ci])
                  - instructions([sys.executable, "-c", CALL, path, "skip"]))
            rs = (instructions([exe, path, str(fs), "1", mode])
                  - instructions([exe, path, str(fs), "0", mode]))
            print(f"instructions of one call, {label}: from Python {py / 1e9:.4f} G, from Rust "
                  f"{rs / 1e9:.4f} G: binding overhead {100 * (py / rs - 1):+.2f} %")

    for kind in ("f64", "f32"):
        for ci in ("default", "none"):
            out = subprocess.run([sys.executable, "-c", MEM, path, kind, ci], capture_output=True,
                                 text=True, check=True).stdout.split()
            before, peak, traced = (int(v) for v in out)
            print(f"memory, {kind} input, ci {ci}: RSS {before / 1024:.0f} MB with the record "
                  f"loaded, peak {peak / 1024:.0f} MB during fogkit.allan "
                  f"(+{(peak - before) / 1024:.0f} MB; the phase is {(a.samples + 1) * 8 / 2**20:.0f} MB); "
                  f"numpy/Python allocations during the call {traced / 2**20:.1f} MB")


if __name__ == "__main__":
    main()
