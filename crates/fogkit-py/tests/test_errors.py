"""Bad input: ValueError with the CLI's one-line message; the dtype rule."""

import numpy as np
import pytest

import fogkit
from conftest import cli_error

X = np.random.default_rng(0).normal(size=4000)


@pytest.mark.parametrize(
    "flags,call",
    [
        (["--despike-window", "4"], lambda: fogkit.compensate(X, despike_window=4)),
        (["--despike-passes", "0"], lambda: fogkit.compensate(X, despike_passes=0)),
        (["--smooth", "sg:4:2"], lambda: fogkit.compensate(X, smooth="sg:4:2")),
        (["--smooth", "sg5", "--passes", "101"], lambda: fogkit.compensate(X, passes=101)),
        (["--segment", "2"], lambda: fogkit.compensate(X, segment=2)),
        (["--scale", "0"], lambda: fogkit.compensate(X, scale=0.0)),
        (["--sample-rate", "-5"], lambda: fogkit.compensate(X, sample_rate=-5.0)),
    ],
)
def test_compensate_errors_are_the_clis(tmp_path, cli, flags, call):
    f = tmp_path / "x.f64"
    X.tofile(f)
    want = cli_error(cli("compensate", f, "-o", tmp_path / "o.csv", *flags, check=False))
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == want


@pytest.mark.parametrize(
    "flags,call",
    [
        (["--ci", "1.5"], lambda: fogkit.allan(X, 100.0, ci=1.5)),
        (["--taus", "log:0"], lambda: fogkit.allan(X, 100.0, taus="log:0")),
        (["--taus", "bogus"], lambda: fogkit.allan(X, 100.0, taus="bogus")),
        (["--json", "fit.json"], lambda: fogkit.fit_noise(X, 100.0)),
    ],
)
def test_allan_errors_are_the_clis(tmp_path, cli, flags, call):
    f = tmp_path / "x.f64"
    X.tofile(f)
    flags = [str(tmp_path / a) if a.endswith(".json") else a for a in flags]
    want = cli_error(cli("allan", f, "--sample-rate", "100", *flags, check=False))
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == want


def test_simulate_errors_are_the_clis(cli):
    for flags, kw in [
        (["--duration", "-1"], dict(duration=-1.0)),
        ([], {}),
        (["--preset", "paper", "--filter", "ma:0"], dict(preset="paper", filter="ma:0")),
        (["--preset", "paper", "--quantum", "0.1", "--quantize"], dict(preset="paper", quantum=0.1, quantize=True)),
        (["--positions", "0,180", "--dwell", "-3"], dict(positions=[0, 180], dwell=-3.0)),
    ]:
        want = cli_error(cli("simulate", *flags, "-o", "/dev/null", check=False))
        with pytest.raises(ValueError) as e:
            fogkit.simulate(**kw)
        assert str(e.value) == want


def test_read_errors_are_the_clis(tmp_path, cli):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,rate\n0,1\n0.01,12;5\n0.02,3\n")
    eu = tmp_path / "eu.csv"
    eu.write_text("t;rate\n0;1,5\n")
    cases = [
        ([bad], dict()),
        ([tmp_path / "missing.csv"], dict()),
        ([bad, "--column", "nope"], dict(column="nope")),
        ([bad, "--delimiter", "x"], dict(delimiter="x")),
        ([bad, "--decimal-comma"], dict(decimal_comma=True)),
        ([bad, "--format", "f64le", "--time-unit", "ms"], dict(format="f64le", time_unit="ms")),
        ([bad, "--sample-rate", "50"], dict(sample_rate=50.0)),
        ([eu], dict()),
    ]
    for args, kw in cases:
        want = cli_error(cli("stats", *args, check=False))
        with pytest.raises(ValueError) as e:
            fogkit.read(args[0], **kw)
        assert str(e.value) == want, (args, kw)


@pytest.mark.parametrize(
    "bad,what",
    [
        (np.zeros((3, 4)), "one-dimensional array, found 2 dimensions"),
        (np.zeros(()), "found 0 dimensions"),
        (np.zeros(5, dtype=complex), "complex"),
        (np.array([1, None], dtype=object), "object"),
        (np.array(["1.0", "2.0"]), "string"),
        (np.array([True, False]), "boolean"),
        (np.array(["2020-01-01"], dtype="datetime64[D]"), "datetime"),
        ([[1.0], [2.0]], "2 dimensions"),
    ],
)
def test_refused_arrays(bad, what):
    for f in (lambda: fogkit.allan(bad, 1.0), lambda: fogkit.compensate(bad),
              lambda: fogkit.stats(bad), lambda: fogkit.fit_noise(bad, 1.0, unit="deg/s")):
        with pytest.raises(ValueError, match=what):
            f()


@pytest.mark.parametrize("dt", ["<f4", ">f8", "<i2", "<i8", "<u4", "<f2"])
def test_converted_dtypes_give_the_f64_result(dt):
    y = (X * 100).astype(dt)
    ref = fogkit.allan(y.astype(np.float64), 10.0)
    got = fogkit.allan(y, 10.0)
    assert not fogkit.is_zero_copy(y)
    for k in ref:
        assert np.array_equal(got[k], ref[k])
    # a list and a strided view are converted too
    assert np.array_equal(fogkit.allan(list(X[:100]), 1.0)["dev"], fogkit.allan(X[:100], 1.0)["dev"])
    assert np.array_equal(fogkit.allan(X[::2], 1.0)["dev"], fogkit.allan(X[::2].copy(), 1.0)["dev"])


def test_non_finite_samples():
    y = X.copy()
    y[17] = np.nan
    for f in (lambda: fogkit.compensate(y), lambda: fogkit.stats(y), lambda: fogkit.allan(y, 1.0)):
        with pytest.raises(ValueError, match="<array>: sample 17 is not finite"):
            f()
    with pytest.raises(ValueError, match="<array>: no samples"):
        fogkit.compensate(np.zeros(0))


def test_unknown_choices():
    for f, msg in [
        (lambda: fogkit.compensate(X, detrend="linear"), "--detrend: expected segmented, classic, lsq or none"),
        (lambda: fogkit.compensate(X, despike="median"), "--despike: expected hampel or none"),
        (lambda: fogkit.allan(X, 1.0, dev="xdev"), "--dev"),
        (lambda: fogkit.allan(X, 1.0, data="phase"), "--data: expected rate or angle"),
        (lambda: fogkit.compensate(X, unit="furlong"), "--unit"),
        (lambda: fogkit.simulate(preset="lab"), "--preset: unknown preset"),
        (lambda: fogkit.simulate(preset="paper", rotate=6.0, positions=[0, 90]), "--rotate cannot be used with --positions"),
        (lambda: fogkit.read("x.csv", missing="drop"), "--missing"),
        (lambda: fogkit.allan(np.zeros(60_000), 1.0, taus="all"), "add --force"),
    ]:
        with pytest.raises(ValueError, match=msg):
            f()
    with pytest.raises(TypeError):
        fogkit.allan(X, 1.0, window=3)  # not a keyword of allan
