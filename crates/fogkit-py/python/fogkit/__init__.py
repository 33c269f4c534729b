"""fogkit: compensation and noise analysis of fiber-optic gyroscope output.

The Rust library of the ``fogkit`` command-line tool on numpy arrays: the
same numbers as the CLI on the same data, computed with the GIL released.

Functions (keyword arguments are the CLI's flags, ``--despike-window`` is
``despike_window``, with the same defaults):

* ``read(path, ...)``: a recording, any format the CLI reads
* ``compensate(x, ...)``: despike -> detrend -> smooth; (columns, report)
* ``characterise(x, sample_rate, ...)``: one row of ``fogkit batch``'s summary
* ``allan(x, sample_rate, ...)``: the Allan family with bounds (CURVE.csv)
* ``fit_noise(x, sample_rate, ...)``: IEEE-952 noise terms (FIT.json)
* ``stats(x, sample_rate, ...)``: mean, variance, bias stability
* ``simulate(...)``: a synthetic recording and its truth
* ``budget(lat, ...)``: the north-finder error budget (eq. 2)
* ``northfind(x, lat=..., pos=... | positions=...)``: the heading

Input arrays: a one-dimensional C-contiguous float64 array is read in
place, without a copy (``is_zero_copy(x)`` says whether it is); any other
integer or floating array, or a sequence numpy turns into one, is
converted to float64 with one copy; boolean, complex, object, string and
datetime arrays, and arrays with more than one dimension, are refused with
ValueError. Errors are ValueError with the CLI's one-line message.

>>> import numpy as np, fogkit
>>> x = np.random.default_rng(0).normal(size=10_000)
>>> curve = fogkit.allan(x, sample_rate=100.0)
>>> cols, report = fogkit.compensate(x, sample_rate=100.0)
"""

from ._fogkit import (
    __version__,
    allan,
    budget,
    characterise,
    compensate,
    fit_noise,
    is_zero_copy,
    northfind,
    read,
    simulate,
    stats,
)

__all__ = [
    "__version__",
    "allan",
    "budget",
    "characterise",
    "compensate",
    "fit_noise",
    "is_zero_copy",
    "northfind",
    "read",
    "simulate",
    "stats",
]
