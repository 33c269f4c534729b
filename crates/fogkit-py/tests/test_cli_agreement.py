"""The Python functions give the CLI's numbers on the same data, to the last
bit: the CLI writes shortest round-trip numbers, which read back exactly."""

import inspect
import re

import numpy as np
import pytest

import fogkit
from conftest import load_json, read_csv

# keys that name the input: a file for the CLI, "<array>" for an array
INPUT_KEYS = ("input", "input_report")


def strip_input(d):
    return {k: v for k, v in d.items() if k not in INPUT_KEYS}


def same(a, b):
    """Bit-for-bit equality of float arrays (NaN where both are NaN)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    both_nan = np.isnan(a) & np.isnan(b)
    assert np.array_equal(a[~both_nan], b[~both_nan]), np.flatnonzero((a != b) & ~both_nan)[:5]


@pytest.fixture(scope="module")
def paper(tmp_path_factory, fogkit_bin):
    """A paper-preset record (spikes, drift, temperature) written by the CLI."""
    import subprocess

    d = tmp_path_factory.mktemp("paper")
    rec, truth = d / "rec.csv", d / "truth.csv"
    subprocess.run(
        [str(fogkit_bin), "simulate", "--preset", "paper", "--seed", "7", "--duration", "120",
         "-o", str(rec), "--truth", str(truth)],
        check=True,
    )
    return rec, truth


def test_simulate_matches_cli(paper):
    rec_path, truth_path = paper
    rec, truth = fogkit.simulate(preset="paper", seed=7, duration=120)
    cli_rec, cli_truth = read_csv(rec_path), read_csv(truth_path)
    assert sorted(rec) == sorted(cli_rec)
    for k in cli_rec:
        same(rec[k], cli_rec[k])
    for k in cli_truth:
        same(truth[k], cli_truth[k])


def test_simulate_positions_matches_cli(tmp_path, cli):
    out = tmp_path / "pos.csv"
    cli("simulate", "--preset", "paper", "--seed", "2", "--positions", "0,90,180,270",
        "--dwell", "20", "--turn", "3", "-o", out)
    rec, _ = fogkit.simulate(preset="paper", seed=2, positions=[0, 90, 180, 270], dwell=20, turn=3)
    c = read_csv(out)
    for k in c:
        same(rec[k], c[k])
    assert np.isnan(rec["pos"]).any()  # turning


def test_read_matches_cli_columns(paper, tmp_path, cli):
    rec_path, _ = paper
    r = fogkit.read(rec_path)
    c = read_csv(rec_path)
    same(r["rate"], c["rate"])
    same(r["t"], c["t"])
    assert r["sample_rate_hz"] == 100.0
    assert r["columns"] == ["t", "rate", "temp"]
    assert r["rate_column"] == "rate" and r["time_column"] == "t"
    assert r["input_report"]["rows"] == len(c["rate"])
    # another column by name and by index
    same(fogkit.read(rec_path, column="temp")["rate"], c["temp"])
    same(fogkit.read(rec_path, column=3)["rate"], c["temp"])


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        ([], {}),
        (["--despike-window", "7", "--despike-threshold", "3.5", "--detrend", "classic",
          "--smooth", "sg:7:2", "--passes", "2"],
         dict(despike_window=7, despike_threshold=3.5, detrend="classic", smooth="sg:7:2", passes=2)),
        (["--despike", "none", "--detrend", "lsq", "--segment", "700", "--smooth", "none"],
         dict(despike="none", detrend="lsq", segment=700, smooth="none")),
        (["--despike-passes", "2", "--despike-block", "500"], dict(despike_passes=2, despike_block=500)),
    ],
)
def test_compensate_matches_cli(paper, tmp_path, cli, flags, kwargs):
    rec_path, _ = paper
    out, rep = tmp_path / "out.csv", tmp_path / "rep.json"
    cli("compensate", rec_path, "--scale", "34000", "-q", "-o", out, "--report", rep, *flags)
    r = fogkit.read(rec_path)
    cols, report = fogkit.compensate(r["rate"], sample_rate=r["sample_rate_hz"], scale=34000, **kwargs)
    c = read_csv(out)
    for k in ("raw", "despiked", "trend", "detrended", "compensated"):
        same(cols[k], c[k])
    assert np.array_equal(cols["outlier"], np.array(c["outlier"]) == 1)
    assert cols["outlier"].dtype == bool
    cli_report = load_json(rep)
    assert strip_input(report) == strip_input(cli_report)
    assert list(report) == list(cli_report)  # same keys, same order


def test_compensate_without_unit_or_rate(tmp_path, cli):
    x = np.random.default_rng(11).normal(100.0, 3.0, 5000)
    f = tmp_path / "x.f64"
    x.tofile(f)  # little-endian on this machine
    rep = tmp_path / "rep.json"
    cli("compensate", f, "-q", "-o", tmp_path / "o.csv", "--report", rep)
    _, report = fogkit.compensate(x)
    assert strip_input(report) == strip_input(load_json(rep))
    assert report["raw_deg_h"] is None and report["sample_rate_hz"] is None


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        ([], {}),
        (["--dev", "mdev", "--taus", "decade", "--ci", "0.95"], dict(dev="mdev", taus="decade", ci=0.95)),
        (["--dev", "totdev", "--taus", "log:5"], dict(dev="totdev", taus="log:5")),
        (["--dev", "hdev", "--taus", "0.1,1,10"], dict(dev="hdev", taus="0.1,1,10")),
        (["--dev", "tdev"], dict(dev="tdev")),
    ],
)
def test_allan_matches_cli(paper, tmp_path, cli, flags, kwargs):
    rec_path, _ = paper
    out = tmp_path / "curve.csv"
    cli("allan", rec_path, "--scale", "34000", "-q", "-o", out, *flags)
    r = fogkit.read(rec_path)
    curve = fogkit.allan(r["rate"], r["sample_rate_hz"], **kwargs)
    c = read_csv(out)
    assert list(curve) == list(c) == ["tau", "m", "n", "alpha", "dev", "lo", "hi"]
    for k in c:
        same(curve[k], c[k])
    assert curve["m"].dtype == np.int64


def test_allan_angle_binary_matches_cli(tmp_path, cli):
    phase = np.cumsum(np.random.default_rng(5).normal(size=20_000)) * 0.01
    f = tmp_path / "phase.f64"
    phase.tofile(f)
    out = tmp_path / "c.csv"
    cli("allan", f, "--sample-rate", "100", "--data", "angle", "--dev", "ohdev", "-q", "-o", out)
    curve = fogkit.allan(phase, 100.0, data="angle", dev="ohdev")
    for k, v in read_csv(out).items():
        same(curve[k], v)


@pytest.mark.parametrize("data", ["rate", "angle"])
def test_fit_noise_matches_cli(tmp_path, cli, data):
    rec, _ = fogkit.simulate(preset="fog", duration=1800, seed=4)
    x = rec["rate"] if data == "rate" else np.cumsum(rec["rate"]) / 100.0
    f = tmp_path / "x.f64"
    x.tofile(f)
    fit_path = tmp_path / "fit.json"
    cli("allan", f, "--sample-rate", "100", "--scale", "34000", "--data", data, "-q",
        "-o", tmp_path / "c.csv", "--json", fit_path)
    fit = fogkit.fit_noise(x, 100.0, scale=34000, data=data)
    cli_fit = load_json(fit_path)
    assert strip_input(fit) == strip_input(cli_fit)
    assert list(fit) == list(cli_fit)
    assert fit["arw_deg_sqrt_h"] is not None


def test_stats_matches_cli_over_reading_chunks(tmp_path, cli):
    # longer than two of the CLI's 65536-sample reading chunks: the summary
    # is merged chunk by chunk, and the Python one is too
    rec, _ = fogkit.simulate(duration=1500, seed=9)
    f = tmp_path / "s.csv"
    cli("simulate", "--duration", "1500", "--seed", "9", "-o", f)
    p = cli("stats", f, "--scale", "34000", "--window", "1,10,100,1000", "--json", "-q")
    import json

    cli_stats = json.loads(p.stdout)
    s = fogkit.stats(rec["rate"], 100.0, scale=34000, window=[1, 10, 100, 1000])
    assert strip_input(s) == strip_input(cli_stats)
    assert s["bias_stability"][3]["unsupported"] == "fewer than two whole windows in the record"
    # no sample rate: the windows say why
    p = cli("stats", f, "--time-column", "none", "--json", "-q")
    assert strip_input(fogkit.stats(rec["rate"])) == strip_input(json.loads(p.stdout))


def test_read_binary_and_options(tmp_path):
    x = np.random.default_rng(3).normal(size=1000)
    for fmt, dt in [("f32le", "<f4"), ("i16be", ">i2"), ("f64be", ">f8"), ("i32le", "<i4")]:
        y = (x * 1000).astype(dt)
        f = tmp_path / f"x.{fmt}"
        y.tofile(f)
        r = fogkit.read(f, format=fmt, sample_rate=10.0)
        same(r["rate"], y.astype(np.float64))
        assert r["t"] is None and r["sample_rate_hz"] == 10.0 and r["format"] == fmt
    # a European Excel CSV, with missing cells interpolated
    f = tmp_path / "eu.csv"
    f.write_text("time;rate\n0;1,5\n0,01;NA\n0,02;2,5\n")
    r = fogkit.read(f, delimiter=";", decimal_comma=True, missing="interpolate")
    same(r["rate"], [1.5, 2.0, 2.5])
    assert r["input_report"]["interpolated"] == 1 and r["time_column"] == "time"
    # time in ms
    f = tmp_path / "ms.csv"
    f.write_text("t,rate\n0,1\n10,2\n20,3\n")
    assert fogkit.read(f, time_unit="ms")["sample_rate_hz"] == 100.0


def _help_defaults(cli, command):
    """flag -> default text from `fogkit COMMAND --help` (each `[default: X]`
    belongs to the flag line above it)."""
    out, flag = {}, None
    for line in cli(command, "--help").stdout.splitlines():
        m = re.match(r"\s+(?:-\w, )?--([a-z0-9-]+)", line)
        if m:
            flag = m.group(1).replace("-", "_")
        d = re.search(r"\[default: ([^\]]+)\]", line)
        if d and flag:
            out[flag] = d.group(1)
    return out


@pytest.mark.parametrize("command,func", [("compensate", fogkit.compensate), ("allan", fogkit.allan),
                                          ("stats", fogkit.stats), ("simulate", fogkit.simulate),
                                          ("budget", fogkit.budget), ("northfind", fogkit.northfind)])
def test_defaults_are_the_clis(cli, command, func):
    helpd = _help_defaults(cli, command)
    sig = inspect.signature(func)
    compared = 0
    for name, p in sig.parameters.items():
        # None: the preset's or the command's own rule decides, as without the flag
        if name not in helpd or p.default in (inspect.Parameter.empty, None):
            continue
        want = helpd[name]
        got = p.default
        if isinstance(got, (list, tuple)):
            got = ",".join(f"{v:g}" for v in got)
        elif isinstance(got, bool):
            continue
        assert str(got) == want or (isinstance(got, float) and float(want) == got), (name, got, want)
        compared += 1
    assert compared >= {"compensate": 9, "allan": 4, "stats": 2, "simulate": 1, "budget": 7, "northfind": 3}[command], helpd


def test_allan_without_bounds_is_the_same_deviation():
    x = np.random.default_rng(21).normal(size=30_000)
    full = fogkit.allan(x, 10.0, taus="log:10")
    dev_only = fogkit.allan(x, 10.0, taus="log:10", ci=None)
    assert list(dev_only) == ["tau", "m", "n", "dev"]
    for k in dev_only:
        assert np.array_equal(dev_only[k], full[k])


def test_allan_overflow_error_is_the_clis(tmp_path, cli):
    x = np.array([1.7e308, 1.7e308, -1.7e308, -1.7e308] * 4)
    f = tmp_path / "big.f64"
    x.tofile(f)
    from conftest import cli_error

    want = cli_error(cli("allan", f, "--sample-rate", "1", check=False))
    with pytest.raises(ValueError) as e:
        fogkit.allan(x, 1.0)
    assert str(e.value) == want.replace(str(f), "<array>")


def test_read_warns_of_an_implausible_time_unit(tmp_path, cli):
    f = tmp_path / "ms.csv"
    f.write_text("t,rate\n" + "".join(f"{10 * i},{i % 7}\n" for i in range(50)))
    cli_warning = [l for l in cli("stats", f, "-q").stderr.splitlines() if l.startswith("warning: ")]
    assert cli_warning
    with pytest.warns(UserWarning) as w:
        r = fogkit.read(f)
    assert [f"warning: {x.message}" for x in w] == cli_warning
    assert r["input_report"]["warnings"] == [cli_warning[0].split(": ", 2)[2]]


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        ([], {}),
        (["--method", "two", "--heading", "30", "--scale-error", "100", "--lat-error", "0.01",
          "--disturbance", "0.05"], dict(method="two", heading=30.0, scale_error=100.0, lat_error=0.01,
                                        disturbance=0.05)),
        (["--method", "multi", "--positions", "6", "--bias-error", "0.1"],
         dict(method="multi", positions=6, bias_error=0.1)),
        (["--method", "two", "--heading", "0"], dict(method="two", heading=0.0)),
    ],
)
def test_budget_matches_cli(cli, flags, kwargs):
    import json

    p = cli("budget", "--lat", "39.9", "--json", *flags)
    assert fogkit.budget(39.9, **kwargs) == json.loads(p.stdout)


def test_budget_with_noise_matches_cli(tmp_path, cli):
    import json

    rec, _ = fogkit.simulate(preset="fog", duration=1800, seed=4)
    fit = fogkit.fit_noise(rec["rate"], 100.0, scale=34000)
    f = tmp_path / "fit.json"
    f.write_text(json.dumps(fit))
    want = json.loads(cli("budget", "--lat", "30.25", "--noise", f, "--dwell", "120", "--json").stdout)
    got = fogkit.budget(30.25, noise=fit, dwell=120.0)
    assert got.pop("noise_file") == "<dict>" and want.pop("noise_file") == str(f)
    want["notes"] = [n.replace(str(f), "<dict>") for n in want["notes"]]
    assert got == want
    # a path gives the file's name, as the CLI does
    got = fogkit.budget(30.25, noise=f, dwell=120.0)
    assert got["noise_file"] == str(f) and got["sigma_vs_dwell"] == want["sigma_vs_dwell"]


def test_budget_errors_are_the_clis(cli):
    from conftest import cli_error

    for flags, kw in [
        (["--lat", "95"], dict(lat=95.0)),
        (["--lat", "30", "--method", "six"], dict(lat=30.0, method="six")),
        (["--lat", "30", "--scale-error", "-1"], dict(lat=30.0, scale_error=-1.0)),
        (["--lat", "30", "--dwell", "60"], dict(lat=30.0, dwell=60.0)),
        (["--lat", "30", "--method", "multi", "--positions", "2"], dict(lat=30.0, method="multi", positions=2)),
    ]:
        want = cli_error(cli("budget", *flags, check=False))
        with pytest.raises(ValueError) as e:
            fogkit.budget(**kw)
        assert str(e.value) == want
    with pytest.raises(ValueError, match="no usable noise term"):
        fogkit.budget(30.0, noise={"arw_deg_sqrt_h": None}, dwell=60.0)


@pytest.mark.parametrize("method", ["auto", "two", "multi"])
def test_northfind_with_pos_matches_cli(tmp_path, cli, method):
    import json

    f = tmp_path / "four.csv"
    angles = "0,180" if method == "two" else "0,90,180,270,0"
    cli("simulate", "--preset", "paper", "--heading", "37", "--positions", angles, "--dwell", "40",
        "--turn", "5", "--seed", "3", "-o", f)
    want = json.loads(cli("northfind", f, "--lat", "30.25", "--scale", "34000", "--method", method,
                          "--json", "-q").stdout)
    r = fogkit.read(f, extra=["pos"])
    assert np.isnan(r["extra"]["pos"]).any()  # empty while turning
    same(r["extra"]["pos"], read_csv(f)["pos"])
    got = fogkit.northfind(r["rate"], lat=30.25, pos=r["extra"]["pos"], t=r["t"], scale=34000,
                           method=method)
    assert strip_input(got) == strip_input(want)


def test_northfind_positions_found_from_the_rate_match_cli(tmp_path, cli):
    import json

    f = tmp_path / "log.csv"
    cli("simulate", "--preset", "paper", "--heading", "120", "--positions", "0,90,180,270",
        "--dwell", "40", "--turn", "5", "--seed", "8", "--axis-tilt", "10", "-o", f)
    want = json.loads(cli("northfind", f, "--lat", "30.25", "--scale", "34000", "--sample-rate", "100",
                          "--positions", "0,90,180,270", "--json", "-q").stdout)
    r = fogkit.read(f, sample_rate=100.0)
    got = fogkit.northfind(r["rate"], lat=30.25, positions=[0, 90, 180, 270], t=r["t"],
                           sample_rate=100.0, scale=34000)
    assert strip_input(got) == strip_input(want)
    assert got["dwells_found"] and len(got["positions"]) == 4


def test_northfind_errors_are_the_clis(tmp_path, cli):
    from conftest import cli_error

    x = np.zeros(1000)
    f = tmp_path / "x.csv"
    f.write_text("rate\n" + "0\n" * 1000)
    for flags, kw in [
        (["--lat", "91"], dict(lat=91.0, pos=x)),
        (["--lat", "30"], dict(lat=30.0, pos=x)),
        (["--lat", "30", "--scale", "34000", "--settle", "-1"], dict(lat=30.0, scale=34000.0, settle=-1.0, pos=x)),
        (["--lat", "30", "--scale", "34000", "--positions", "0,x"], dict(lat=30.0, scale=34000.0, positions="0,x")),
    ]:
        want = cli_error(cli("northfind", f, *flags, check=False)).replace(str(f), "<array>")
        with pytest.raises(ValueError) as e:
            fogkit.northfind(x, **kw)
        assert str(e.value) == want
