"""No copy of a contiguous float64 input, and the GIL released while
computing."""

import threading
import tracemalloc

import numpy as np

import fogkit

N = 2_000_000  # 16 MB of float64


def peak_numpy_bytes(f):
    """Peak bytes allocated through Python's allocators (numpy's array data
    is traced by tracemalloc) while f runs; the library's own Rust buffers
    are not, so this is the cost of the binding on the Python side."""
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        f()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_contiguous_f64_is_not_copied():
    x = np.random.default_rng(1).normal(size=N)
    assert fogkit.is_zero_copy(x)
    # angle input is the phase itself: nothing of the record's size at all
    assert peak_numpy_bytes(lambda: fogkit.allan(x, 100.0, data="angle")) < N * 8 / 20
    assert peak_numpy_bytes(lambda: fogkit.allan(x, 100.0)) < N * 8 / 20
    assert peak_numpy_bytes(lambda: fogkit.stats(x, 100.0)) < N * 8 / 20
    # the positive control: float32 is converted, one float64 copy
    x32 = x.astype(np.float32)
    assert not fogkit.is_zero_copy(x32)
    assert peak_numpy_bytes(lambda: fogkit.allan(x32, 100.0)) >= N * 8


def test_compensate_returns_the_input_as_raw():
    x = np.random.default_rng(2).normal(size=10_000)
    cols, _ = fogkit.compensate(x)
    assert cols["raw"] is x
    # a converted input: raw is its float64 copy
    y = np.arange(1000, dtype=np.int32)
    cols, _ = fogkit.compensate(y, despike="none")
    assert cols["raw"].dtype == np.float64 and np.array_equal(cols["raw"], y)
    # the outputs are new arrays that own their memory (Rust vectors handed over)
    assert not np.shares_memory(cols["compensated"], y)


def test_input_is_not_modified_and_readonly_input_works():
    x = np.random.default_rng(3).normal(size=50_000)
    x.setflags(write=False)
    before = x.copy()
    fogkit.compensate(x)
    fogkit.allan(x, 10.0)
    assert np.array_equal(x, before)


def test_two_threads_in_parallel_give_the_serial_results():
    xs = [np.random.default_rng(s).normal(size=400_000) for s in (10, 11)]
    serial = [fogkit.allan(x, 100.0, taus="log:20") for x in xs]
    out = [None, None]

    def work(i):
        out[i] = fogkit.allan(xs[i], 100.0, taus="log:20")

    ts = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for a, b in zip(out, serial):
        for k in a:
            assert np.array_equal(a[k], b[k])


def test_python_runs_while_allan_computes():
    # while one thread is inside fogkit.allan (py.allow_threads), this
    # thread keeps running Python code; were the GIL held through the call,
    # this loop could run only after it returned, while the worker thread
    # ends (microseconds: a few hundred turns at most)
    x = np.random.default_rng(4).normal(size=4_000_000)
    started = threading.Event()

    def work():
        started.set()
        fogkit.allan(x, 100.0, taus="log:30")

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    spins = 0
    while t.is_alive():
        spins += 1
    t.join()
    assert spins > 20_000, spins
