#!/usr/bin/env python3
"""Mutation fuzzing of the `fogkit` binary, whole process as a user runs it.

Takes seed inputs (records made by `fogkit simulate`, and the readers' fuzz
corpus), mutates them (bit flips, byte insertions and deletions, truncation,
duplicated or swapped lines, numbers replaced by extreme values, control
characters, line-ending changes), and runs `stats`, `allan`,
`compensate` and `northfind` on each with a few flag sets, in a fresh folder, under a
timeout. Each run is classified:

* panic      exit 101, or killed by a signal (abort, segfault)
* hang       still running after --timeout seconds
* odd exit   any exit code other than 0 and 2
* bad error  on exit 2: not exactly one "error:" line (others may only be
             "note:"/"warning:" lines), a line of > 1000 bytes, raw
             control characters on standard error, or an error that does
             not name the input file
* leftover   on exit 2: any file left in the folder but the input (a
             partial output or a hidden temporary file); on exit 0: a
             hidden temporary file

and the counts are printed as JSON (and the first few cases of each kind,
with the command, for reproduction). Exit status 1 if any count is not zero.

Usage: python3 scripts/fuzz/mutate_cli.py [--bin target/release/fogkit]
       [--cases 3000] [--seed 1] [--timeout 20] [--jobs 2]
"""
import argparse
import concurrent.futures
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))

EXTREMES = [b"1e308", b"-1e308", b"1.79e308", b"5e-324", b"nan", b"inf", b"-inf",
            b"0", b"-0", b"1e-308", b"99999999999999999999", b"", b"x", b"1,5",
            b"0x10", b"1e309", b"--1", b"+", b"."]
CONTROL = [b"\x1b[2J", b"\x1b]0;X\x07", b"\x00", b"\r", b"\x0c", b"\x7f", b"\xff\xfe"]

# (command, extra flags, input kind): text files get the text flag sets,
# binary files the binary ones
TEXT_RUNS = [
    ["stats", "{in}", "--json"],
    ["stats", "{in}", "--sample-rate", "100", "--scale", "34000"],
    ["allan", "{in}", "--sample-rate", "100", "--scale", "34000", "--json", "fit.json", "-o", "c.csv"],
    ["allan", "{in}", "--scale", "34000", "--plot", "a.svg", "-o", "c.csv"],
    ["compensate", "{in}", "-o", "o.csv", "--report", "r.json"],
    ["compensate", "{in}", "--sample-rate", "100", "-o", "o.csv", "--missing", "interpolate"],
    ["compensate", "{in}", "-o", "o.csv", "--plot", "figs"],
    ["northfind", "{in}", "--lat", "30", "--scale", "34000", "--json"],
    ["northfind", "{in}", "--lat", "30", "--scale", "34000", "--plot", "n.png"],
    # lenient reading, so that more mutated files get through to the numerics
    ["stats", "{in}", "--sample-rate", "100", "--missing", "skip", "--time-column", "none"],
    ["allan", "{in}", "--sample-rate", "100", "--missing", "interpolate", "--time-column", "none",
     "--scale", "34000", "--json", "fit.json", "--plot", "a.png", "-o", "c.csv"],
    ["compensate", "{in}", "--sample-rate", "100", "--missing", "skip", "--time-column", "none",
     "-o", "o.csv", "--report", "r.json", "--plot", "figs"],
]
BIN_RUNS = [
    ["stats", "{in}", "--format", "f64le", "--sample-rate", "100"],
    ["allan", "{in}", "--format", "f64le", "--sample-rate", "100", "--scale", "34000", "--json", "fit.json", "-o", "c.csv"],
    ["compensate", "{in}", "--format", "i16le", "--sample-rate", "100", "-o", "o.csv"],
    ["allan", "{in}", "--format", "f32be", "--sample-rate", "10", "--plot", "a.png", "-o", "c.csv"],
]


def seeds(fogkit, work):
    """Seed inputs: small simulated records and the readers' corpus."""
    out = []
    sims = [
        ("paper.csv", ["--preset", "paper", "--duration", "20"]),
        ("static.csv", ["--duration", "30", "--sample-rate", "100", "--arw", "0.005",
                        "--bias-instability", "0.05", "--scale", "34000"]),
        ("pos.csv", ["--preset", "paper", "--positions", "0,90", "--dwell", "5", "--turn", "1"]),
    ]
    for name, args in sims:
        p = os.path.join(work, name)
        subprocess.run([fogkit, "simulate", "-q", "-o", p] + args, check=True)
        out.append(("text", name, open(p, "rb").read()))
    p = os.path.join(work, "static.f64")
    subprocess.run([fogkit, "simulate", "-q", "--duration", "20", "--sample-rate", "100",
                    "--arw", "0.005", "--output-format", "f64le", "-o", p], check=True)
    out.append(("bin", "static.f64", open(p, "rb").read()))
    corpus = os.path.join(ROOT, "fuzz", "corpus")
    for target, kind in (("read_text", "text"), ("read_binary", "bin")):
        d = os.path.join(corpus, target)
        if os.path.isdir(d):
            for f in sorted(os.listdir(d)):
                data = open(os.path.join(d, f), "rb").read()[1:]  # drop the selector byte
                if data:
                    out.append((kind, f + (".csv" if kind == "text" else ".f64"), data))
    return out


def mutate(rng, data, kind):
    data = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.randrange(9)
        n = len(data)
        if op == 0 and n:  # bit flips
            for _ in range(rng.randint(1, 8)):
                i = rng.randrange(n)
                data[i] ^= 1 << rng.randrange(8)
        elif op == 1:  # insert random bytes
            i = rng.randint(0, n)
            data[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
        elif op == 2 and n:  # delete a range
            i = rng.randrange(n)
            del data[i:i + rng.randint(1, 64)]
        elif op == 3 and n:  # truncate
            del data[rng.randrange(n):]
        elif op == 4 and kind == "text":  # replace a number with an extreme value
            lines = bytes(data).split(b"\n")
            if len(lines) > 1:
                j = rng.randrange(1, len(lines))
                cells = lines[j].split(b",")
                cells[rng.randrange(len(cells))] = rng.choice(EXTREMES)
                lines[j] = b",".join(cells)
                data = bytearray(b"\n".join(lines))
        elif op == 5 and kind == "text":  # duplicate or swap lines
            lines = bytes(data).split(b"\n")
            if len(lines) > 2:
                i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
                if rng.random() < 0.5:
                    lines.insert(i, lines[j])
                else:
                    lines[i], lines[j] = lines[j], lines[i]
                data = bytearray(b"\n".join(lines))
        elif op == 6:  # control characters
            i = rng.randint(0, n)
            data[i:i] = rng.choice(CONTROL)
        elif op == 7 and kind == "text":  # line endings
            data = bytearray(bytes(data).replace(b"\n", rng.choice([b"\r", b"\r\n", b"\n\n"])))
        elif op == 8 and kind == "bin" and n >= 8:  # an extreme f64
            i = rng.randrange(0, n - 7)
            import struct
            data[i:i + 8] = struct.pack("<d", rng.choice(
                [1e308, -1e308, float("nan"), float("inf"), 5e-324, 0.0]))
    return bytes(data)


def run_case(fogkit, case, timeout):
    kind, name, data, args = case
    d = tempfile.mkdtemp(prefix="fogkit-fuzz-")
    try:
        path = os.path.join(d, name)
        with open(path, "wb") as f:
            f.write(data)
        argv = [fogkit] + [a.replace("{in}", name) for a in args]
        try:
            p = subprocess.run(argv, cwd=d, capture_output=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return ("hang", argv, d, data, None)
        err = p.stderr.decode("utf-8", "replace")
        left = sorted(set(os.listdir(d)) - {name})
        if p.returncode == 101 or p.returncode < 0 or p.returncode == 134:
            return ("panic", argv, d, data, p.returncode)
        if p.returncode not in (0, 2):
            return ("odd exit", argv, d, data, p.returncode)
        if p.returncode == 2:
            lines = [l for l in err.splitlines() if l.strip()]
            errors = [l for l in lines if l.startswith("error:")]
            others = [l for l in lines if not l.startswith(("error:", "note:", "warning:"))]
            control = any(ord(c) < 32 and c != "\t" or ord(c) == 127 for c in err.replace("\n", ""))
            if (len(errors) != 1 or others or len(errors[0].encode()) > 1000 or control
                    or name not in errors[0]):
                return ("bad error", argv, d, data, p.returncode)
            if left:
                return ("leftover", argv, d, data, p.returncode)
        hidden = [f for f in left if f.startswith(".")]
        if os.path.isdir(os.path.join(d, "figs")):
            hidden += [f for f in os.listdir(os.path.join(d, "figs")) if f.startswith(".")]
        if hidden:
            return ("leftover", argv, d, data, p.returncode)
        return ("ok", argv, d, data, p.returncode)
    finally:
        shutil.rmtree(d, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "fogkit"))
    ap.add_argument("--cases", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    fogkit = os.path.abspath(a.bin)
    rng = random.Random(a.seed)
    work = tempfile.mkdtemp(prefix="fogkit-seeds-")
    try:
        pool = seeds(fogkit, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    cases = []
    for _ in range(a.cases):
        kind, name, data = rng.choice(pool)
        runs = TEXT_RUNS if kind == "text" else BIN_RUNS
        cases.append((kind, name, mutate(rng, data, kind), rng.choice(runs)))
    counts = {k: 0 for k in ("ok", "panic", "hang", "odd exit", "bad error", "leftover")}
    exits = {}
    examples = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        for verdict, argv, _, data, code in ex.map(lambda c: run_case(fogkit, c, a.timeout), cases):
            counts[verdict] += 1
            exits[str(code)] = exits.get(str(code), 0) + 1
            if verdict != "ok" and len(examples.setdefault(verdict, [])) < 3:
                examples[verdict].append({"argv": argv[1:], "input_head": data[:120].decode("latin-1")})
    print(json.dumps({"cases": a.cases, "seed": a.seed, "counts": counts, "exit_codes": exits,
                      "examples": examples}, indent=1))
    bad = sum(v for k, v in counts.items() if k != "ok")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
