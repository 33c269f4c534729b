"""Type stubs of the fogkit package (the extension module fogkit._fogkit)."""

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: Anything numpy turns into a one-dimensional integer or floating array
#: (float64 C-contiguous arrays are read in place).
ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]

def read(
    path: Union[str, os.PathLike[str]],
    *,
    format: Optional[str] = None,
    delimiter: Optional[str] = None,
    decimal_comma: bool = False,
    column: Optional[Union[str, int]] = None,
    time_column: Optional[Union[str, int]] = None,
    time_unit: Optional[str] = None,
    sample_rate: Optional[float] = None,
    missing: Optional[str] = None,
    extra: Optional[Sequence[str]] = None,
) -> Dict[str, Any]:
    """A recording: ``rate``, ``t`` (or None), ``sample_rate_hz``, ``input``,
    ``format``, ``columns``, ``rate_column``, ``time_column``, ``extra``
    (the ``extra`` columns by name, NaN for empty cells), ``input_report``."""

def compensate(
    x: ArrayLike,
    *,
    sample_rate: Optional[float] = None,
    unit: str = "lsb",
    scale: Optional[float] = None,
    despike: str = "hampel",
    despike_window: int = 15,
    despike_threshold: float = 4.5,
    despike_block: int = 1500,
    despike_passes: int = 1,
    detrend: str = "segmented",
    segment: int = 1500,
    smooth: str = "sg5",
    passes: int = 1,
) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
    """(columns, report): ``raw``, ``despiked``, ``trend``, ``detrended``,
    ``compensated`` (float64), ``outlier`` (bool); the report.json dict."""

def characterise(
    x: ArrayLike,
    sample_rate: float,
    *,
    unit: str = "lsb",
    scale: Optional[float] = None,
    detrend: str = "segmented",
    segment: int = 1500,
) -> Dict[str, Optional[float]]:
    """One recording's figures as one row of ``fogkit batch``'s summary:
    the figure columns after ``id, path, status, error, unit, gaps,
    missing_values`` (``samples`` ... ``rrw_deg_h_sqrt_h_hi``), None where
    not known."""

def allan(
    x: ArrayLike,
    sample_rate: float,
    *,
    dev: str = "oadev",
    taus: str = "octave",
    data: str = "rate",
    ci: Optional[float] = 0.683,
    force: bool = False,
) -> Dict[str, np.ndarray]:
    """The curve: ``tau``, ``m``, ``n``, ``alpha``, ``dev``, ``lo``, ``hi``
    (``ci=None``: ``tau``, ``m``, ``n``, ``dev`` only)."""

def fit_noise(
    x: ArrayLike,
    sample_rate: float,
    *,
    data: str = "rate",
    unit: str = "lsb",
    scale: Optional[float] = None,
    dev: str = "oadev",
    ci: float = 0.683,
) -> Dict[str, Any]:
    """FIT.json of ``fogkit allan --json`` as a dict."""

def stats(
    x: ArrayLike,
    sample_rate: Optional[float] = None,
    *,
    window: Sequence[float] = (10.0, 100.0),
    unit: str = "lsb",
    scale: Optional[float] = None,
) -> Dict[str, Any]:
    """The dict of ``fogkit stats --json``."""

def simulate(
    *,
    preset: Optional[str] = None,
    duration: Optional[float] = None,
    sample_rate: Optional[float] = None,
    seed: int = 1,
    lat: Optional[float] = None,
    heading: Optional[float] = None,
    scale: Optional[float] = None,
    bias: Optional[float] = None,
    arw: Optional[float] = None,
    bias_instability: Optional[float] = None,
    rrw: Optional[float] = None,
    drift: Optional[float] = None,
    drift_period: Optional[float] = None,
    spikes_per_min: Optional[float] = None,
    spike_amplitude: Optional[float] = None,
    positions: Optional[Sequence[float]] = None,
    dwell: Optional[float] = None,
    turn: Optional[float] = None,
    rotate: Optional[float] = None,
    axis_tilt: Optional[float] = None,
    quantize: bool = False,
    no_quantize: bool = False,
    quantum: Optional[float] = None,
    filter: Optional[str] = None,
    flicker_span: Optional[float] = None,
) -> Tuple[Dict[str, F64], Dict[str, F64]]:
    """(record, truth): ``t``, ``rate`` [, ``temp``, ``pos``]; ``t``,
    ``true_rate``, ``bias``, ``trend``, ``noise``, ``spike``."""

def budget(
    lat: float,
    *,
    heading: float = 45.0,
    method: str = "four",
    positions: int = 8,
    bias_error: float = 0.0,
    scale_error: float = 0.0,
    lat_error: float = 0.0,
    disturbance: float = 0.0,
    noise: Optional[Union[Dict[str, Any], str, os.PathLike[str]]] = None,
    dwell: Optional[float] = None,
) -> Dict[str, Any]:
    """The dict of ``fogkit budget --json``."""

def northfind(
    x: ArrayLike,
    *,
    lat: float,
    pos: Optional[ArrayLike] = None,
    positions: Optional[Union[str, Sequence[float]]] = None,
    t: Optional[ArrayLike] = None,
    sample_rate: Optional[float] = None,
    method: str = "auto",
    settle: float = 2.0,
    unit: str = "lsb",
    scale: Optional[float] = None,
) -> Dict[str, Any]:
    """The dict of ``fogkit northfind --json``."""

def is_zero_copy(x: Any) -> bool:
    """Whether ``x`` is read in place (1-D C-contiguous native float64)."""
