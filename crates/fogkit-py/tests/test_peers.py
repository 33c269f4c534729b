"""Agreement with the Python peers on held-out random data (seeds no fogkit
tuning used): allantools for the deviations, scipy for the smoother."""

import allantools
import numpy as np
import pytest
from scipy.signal import savgol_filter

import fogkit

SEEDS = [20261215, 777001, 31337]


def noise(seed, n):
    """White + random-walk + flicker-like (sum of AR(1)) rate noise."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=n)
    x += 0.01 * np.cumsum(rng.normal(size=n))
    a = np.zeros(n)
    e = rng.normal(size=n)
    for rho in (0.99, 0.999):
        a[0] = 0.0
        # AR(1) by recursion in numpy chunks would be slow; a filter is exact
        from scipy.signal import lfilter

        a = a + lfilter([1.0], [1.0, -rho], e) * 0.05
    return x + a


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("dev", ["oadev", "mdev", "adev", "hdev", "ohdev", "tdev", "totdev"])
def test_deviations_match_allantools(seed, dev):
    fs = 50.0
    x = noise(seed, 20_000)
    c = fogkit.allan(x, fs, dev=dev, taus="octave")
    taus = c["tau"]
    t, d, _, n = getattr(allantools, dev)(x, rate=fs, data_type="freq", taus=taus)
    # allantools drops taus it cannot compute; compare where both have one
    common, i, j = np.intersect1d(np.round(taus * fs), np.round(t * fs), return_indices=True)
    assert len(common) >= len(taus) - 2, (taus, t)
    np.testing.assert_allclose(c["dev"][i], d[j], rtol=1e-9, atol=0)
    if dev != "totdev":
        assert np.array_equal(c["n"][i], n[j])


@pytest.mark.parametrize("seed", SEEDS)
def test_angle_input_matches_allantools_phase(seed):
    phase = np.cumsum(noise(seed, 10_000)) * 0.1
    c = fogkit.allan(phase, 10.0, data="angle", dev="oadev", taus="decade")
    t, d, _, _ = allantools.oadev(phase, rate=10.0, data_type="phase", taus=c["tau"])
    np.testing.assert_allclose(c["dev"][: len(d)], d, rtol=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("smooth,w,p", [("sg5", 5, 2), ("sg:7:2", 7, 2), ("sg:11:3", 11, 3), ("sg:9:4", 9, 4)])
def test_smoother_matches_scipy_savgol(seed, smooth, w, p):
    x = np.random.default_rng(seed).normal(size=5000) + np.linspace(0, 3, 5000) ** 2
    cols, _ = fogkit.compensate(x, despike="none", detrend="none", smooth=smooth)
    # polynomial-fit end rows: scipy's mode="interp"
    ref = savgol_filter(x, w, p, mode="interp")
    np.testing.assert_allclose(cols["compensated"], ref, rtol=0, atol=1e-12 * np.abs(x).max())


def test_two_smoothing_passes_are_two_savgols():
    x = np.random.default_rng(SEEDS[0]).normal(size=3000)
    cols, _ = fogkit.compensate(x, despike="none", detrend="none", smooth="sg5", passes=3)
    ref = x
    for _ in range(3):
        ref = savgol_filter(ref, 5, 2, mode="interp")
    np.testing.assert_allclose(cols["compensated"], ref, atol=1e-12)


def test_classic_detrend_is_the_average_point_line():
    # the paper's eq. 6 by hand: K = (P2 - P1)/(n/2), trend K (i - c)
    x = np.random.default_rng(SEEDS[1]).normal(size=3001) + 0.002 * np.arange(3001)
    cols, rep = fogkit.compensate(x, despike="none", detrend="classic", smooth="none")
    n = len(x)
    h = (n + 1) // 2
    k = (x[h:].mean() - x[:h].mean()) / (n / 2)
    trend = k * (np.arange(n) - (n - 1) / 2)
    np.testing.assert_allclose(cols["trend"], trend, atol=1e-12)
    assert rep["segments"][0]["slope"] == pytest.approx(k, rel=1e-12)
