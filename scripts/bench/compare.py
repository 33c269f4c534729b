#!/usr/bin/env python3
"""Time `fogkit compensate` against the Python peers on the same data, one run.

Usage: python3 scripts/bench/compare.py [--samples 10000000] [--repeat 3]
          [--fogkit target/release/fogkit] [--workdir bench-data]
       python3 scripts/bench/compare.py --allan [--repeat 5] [--fogkit-old OLD]

Prints a table of medians (wall seconds, peak RSS in MB) and ratios. The
kernels (SG5, Hampel) are timed separately in criterion (`cargo bench`);
here the Python kernels are timed so the ratios come from one run.

`--allan` (issue 12's allan part) times instead `fogkit allan --dev oadev`
and `--dev mdev` (octave taus, f64le, 10^7 rate samples: the record of
scripts/bench/python_allan.py) against allantools run the same way, as a
whole process (python start-up, imports, reading the file, the deviation,
writing its table), the runs of each alternating; with `--fogkit-old` a
previous build runs alternately too, its curves compared byte for byte.
Each figure: the median wall time, the median CPU time (user + sys) and the
largest peak RSS of its runs.
"""
import argparse, os, subprocess, statistics, sys, time
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import peers  # noqa: E402


def timed_runs(cmd):
    """One run of cmd: (wall s, user + sys s, peak RSS MB)."""
    r = subprocess.run(["/usr/bin/time", "-f", "%e %U %S %M"] + cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"command failed: {' '.join(cmd)}\n{r.stderr}")
    wall, user, sys_, kb = r.stderr.strip().splitlines()[-1].split()
    return float(wall), float(user) + float(sys_), int(kb) / 1024


PEER_ALLAN = r'''
import sys, numpy as np, allantools
x = np.fromfile(sys.argv[1], dtype='<f8')
t, d, e, n = getattr(allantools, sys.argv[2])(x, rate=100.0, data_type='freq', taus='octave')
np.savetxt(sys.argv[3], np.column_stack([t, n, d]), delimiter=',', header='tau,n,dev', comments='')
'''


def allan(a):
    """Issue 12's allan comparison (module docs)."""
    os.makedirs(a.workdir, exist_ok=True)
    path = os.path.join(a.workdir, f"allan_{a.samples}.f64")
    if not os.path.exists(path):
        rng = np.random.default_rng(20261215)  # python_allan.py's record
        x = rng.normal(size=a.samples) + 1e-3 * np.cumsum(rng.normal(size=a.samples))
        x.astype("<f8").tofile(path)
    print(f"{a.samples} rate samples (f64le, {os.path.getsize(path) / 1e6:.0f} MB), 100 Hz, octave taus; "
          f"{a.repeat} alternating runs; load average before: {os.getloadavg()}")
    builds = [("now", a.fogkit)] + ([("old", a.fogkit_old)] if a.fogkit_old else [])
    out = lambda tag: os.path.join(a.workdir, f"allan_{tag}.csv")
    for dev in ("oadev", "mdev"):
        runs = {name: [] for name, _ in builds}
        runs["allantools"] = []
        for _ in range(a.repeat):
            for name, exe in builds:
                runs[name].append(timed_runs([exe, "allan", path, "--format", "f64le", "--sample-rate", "100",
                                              "--dev", dev, "--taus", "octave", "-q", "-o", out(name)]))
            runs["allantools"].append(timed_runs([sys.executable, "-c", PEER_ALLAN, path, dev, out("peer")]))
        if a.fogkit_old:
            same = open(out("now"), "rb").read() == open(out("old"), "rb").read()
            print(f"{dev}: CURVE.csv of the two builds {'identical' if same else 'DIFFERENT'}")
        med = {k: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v), max(r[2] for r in v))
               for k, v in runs.items()}
        for k, v in runs.items():
            print(f"{dev} {k:10}: wall median {med[k][0]:.3f} s (runs {[r[0] for r in v]}), "
                  f"CPU median {med[k][1]:.2f} s, peak RSS {med[k][2]:.0f} MB "
                  f"({med[k][2] / (a.samples * 8 / 2**20):.2f}x the input)")
        for name, _ in builds:
            print(f"{dev} allantools / fogkit {name}: {med['allantools'][0] / med[name][0]:.1f}x wall "
                  f"(target >= 20x), {med['allantools'][1] / med[name][1]:.1f}x CPU")
    print(f"load average after: {os.getloadavg()}")


def timed(cmd, repeat, fresh=None):
    """Median wall s and largest peak RSS MB of `repeat` runs of cmd. With
    `fresh` (the run's output path), that file is removed before each run
    (untimed), so the run writes a new file instead of replacing one."""
    walls, rss = [], []
    for _ in range(repeat):
        if fresh and os.path.exists(fresh):
            os.remove(fresh)
        r = subprocess.run(["/usr/bin/time", "-f", "%e %M"] + cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"command failed: {' '.join(cmd)}\n{r.stderr}")
        wall, kb = r.stderr.strip().splitlines()[-1].split()
        walls.append(float(wall))
        rss.append(int(kb) / 1024)
    return statistics.median(walls), max(rss)


def py_time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


PEER_CSV = r'''
import sys, pandas as pd, numpy as np
sys.path.insert(0, {dir!r})
import peers
df = pd.read_csv({inp!r}, comment='#')
raw = df['rate'].to_numpy(dtype=float)
desp, flags = peers.hampel(raw)
det, trend = peers.detrend_segmented(desp)
comp = peers.sg5(det)
out = pd.DataFrame({{'index': np.arange(len(raw)), 't': df['t'], 'raw': raw, 'despiked': desp,
    'trend': trend, 'detrended': det, 'compensated': comp, 'outlier': flags}})
out.to_csv({out!r}, index=False)
'''

PEER_BIN = r'''
import sys, numpy as np
sys.path.insert(0, {dir!r})
import peers
raw = np.fromfile({inp!r}, dtype='<f8')
desp, flags = peers.hampel(raw)
det, trend = peers.detrend_segmented(desp)
peers.sg5(det).astype('<f8').tofile({out!r})
'''


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=10_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fogkit", default="target/release/fogkit")
    ap.add_argument("--workdir", default="bench-data")
    ap.add_argument("--allan", action="store_true", help="issue 12's allan comparison only")
    ap.add_argument("--fogkit-old", help="with --allan: a previous build, run alternately")
    a = ap.parse_args()
    if a.allan:
        return allan(a)
    os.makedirs(a.workdir, exist_ok=True)
    here = os.path.abspath(os.path.dirname(__file__))
    n = a.samples
    rate = 100.0
    csv = os.path.join(a.workdir, f"rec{n}.csv")
    binf = os.path.join(a.workdir, f"rec{n}.f64")
    if not os.path.exists(csv):
        subprocess.run([a.fogkit, "simulate", "--preset", "paper", "--duration", str(n / rate),
                        "--sample-rate", str(rate), "--seed", "7", "-o", csv], check=True)
    if not os.path.exists(binf):
        import pandas as pd
        pd.read_csv(csv, comment='#')['rate'].to_numpy(dtype='<f8').tofile(binf)
    x = np.fromfile(binf, dtype='<f8')
    assert len(x) == n, (len(x), n)
    print(f"data: {n} samples ({os.path.getsize(csv)/1e6:.0f} MB CSV, {os.path.getsize(binf)/1e6:.0f} MB f64le)")

    rows = []
    bin_cmd = [a.fogkit, "compensate", binf, "--format", "f64le", "--sample-rate", "100",
               "--output-format", "f64le", "-o", os.path.join(a.workdir, "out.f64"), "-q"]
    fk_bin = timed(bin_cmd, a.repeat)
    py_bin = timed([sys.executable, "-c", PEER_BIN.format(dir=here, inp=binf, out=os.path.join(a.workdir, "py.f64"))], a.repeat)
    rows.append(("compensate f64le in/out", fk_bin, py_bin))
    csv_cmd = [a.fogkit, "compensate", csv, "-o", os.path.join(a.workdir, "out.csv"), "-q"]
    fk_csv = timed(csv_cmd, a.repeat)
    py_csv = timed([sys.executable, "-c", PEER_CSV.format(dir=here, inp=csv, out=os.path.join(a.workdir, "py.csv"))], a.repeat)
    rows.append(("compensate CSV in/out", fk_csv, py_csv))

    # the floors: copying the file, and fogkit with every stage `none`
    # (reading, plumbing, writing), beside the default pipeline
    cp = timed(["cp", binf, os.path.join(a.workdir, "copy.f64")], a.repeat)
    passthru = timed([a.fogkit, "compensate", binf, "--format", "f64le", "--sample-rate", "100",
                      "--despike", "none", "--detrend", "none", "--smooth", "none",
                      "--output-format", "f64le", "-o", os.path.join(a.workdir, "pass.f64"), "-q"], a.repeat)
    one_col = os.path.join(a.workdir, f"rate{n}.csv")
    if not os.path.exists(one_col):
        np.savetxt(one_col, x, fmt="%.17g", header="rate", comments="")
    one_cmd = [a.fogkit, "compensate", one_col, "--sample-rate", "100", "--output-format", "f64le",
               "-o", os.path.join(a.workdir, "one.f64"), "-q"]
    fk_one = timed(one_cmd, a.repeat)
    print(f"floors: cp of the f64le file {cp[0]:.3f} s; pass-through f64le (every stage none) "
          f"{passthru[0]:.3f} s = {passthru[0] / cp[0]:.1f}x cp; default pipeline f64le {fk_bin[0]:.3f} s; "
          f"one-column CSV in, f64le out {fk_one[0]:.3f} s")

    # The rows above replace the output of the run before, as a user re-running
    # a command does. Replacing a file costs the kernel work a new file does
    # not (on ext4: the new file's blocks are allocated and its writeback
    # started inside the rename, and the old file's pages are freed there),
    # so the pipeline runs are also timed writing a new file.
    new_bin = timed(bin_cmd[:-2] + [os.path.join(a.workdir, "new.f64"), "-q"], a.repeat,
                    fresh=os.path.join(a.workdir, "new.f64"))
    new_csv = timed(csv_cmd[:-2] + [os.path.join(a.workdir, "new.csv"), "-q"], a.repeat,
                    fresh=os.path.join(a.workdir, "new.csv"))
    new_one = timed(one_cmd[:-2] + [os.path.join(a.workdir, "new1.f64"), "-q"], a.repeat,
                    fresh=os.path.join(a.workdir, "new1.f64"))
    print(f"to a new output file: default pipeline f64le {new_bin[0]:.3f} s (replacing: {fk_bin[0]:.3f} s); "
          f"CSV in, 7 columns out {new_csv[0]:.3f} s (replacing: {fk_csv[0]:.3f} s); "
          f"one-column CSV in, f64le out {new_one[0]:.3f} s (replacing: {fk_one[0]:.3f} s)")

    # agreement of the binary outputs (same definitions, so should agree closely)
    ours = np.fromfile(os.path.join(a.workdir, "out.f64"), dtype='<f8')
    theirs = np.fromfile(os.path.join(a.workdir, "py.f64"), dtype='<f8')
    diff = float(np.max(np.abs(ours - theirs))) if len(ours) == len(theirs) else float('nan')

    print(f"{'job':28} {'fogkit s':>9} {'MB':>7} {'python s':>9} {'MB':>7} {'ratio':>7}")
    for name, (fw, fm), (pw, pm) in rows:
        print(f"{name:28} {fw:9.3f} {fm:7.0f} {pw:9.3f} {pm:7.0f} {pw / fw:6.1f}x")
    print(f"input size in f64: {n * 8 / 1e6:.0f} MB; fogkit peak RSS / input: "
          f"bin {fk_bin[1] / (n * 8 / 1e6):.2f}x, csv {fk_csv[1] / (n * 8 / 1e6):.2f}x")
    print(f"max |fogkit - python| on the compensated f64 output: {diff:.3g}")
    print("python kernels on the same data (median of runs):")
    t_sg = py_time(lambda: peers.sg5(x), max(a.repeat, 5))
    print(f"  scipy savgol_filter(x, 5, 2, mode='interp'): {t_sg:.3f} s")
    for w in (7, 15):
        t_med = py_time(lambda: peers.hampel(x, window=w), a.repeat)
        print(f"  numpy exact Hampel (window {w}, block scale): {t_med:.3f} s")


if __name__ == "__main__":
    main()
