"""flapkit: offline system identification and AFC controller tuning (docs/python.md).

Models are :class:`StateSpace` (discrete-time, SISO, numpy arrays in and out); AFC controller
configurations are dicts in the ``flapkit.afc/1`` form of docs/cli.md (``json.load`` of a file
that ``flapkit tune -o`` wrote works as one). Bad input raises ValueError with the library's
message; a numerical failure RuntimeError.
"""
from __future__ import annotations

import json as _json
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as _np

from ._flapkit import StateSpace, __version__, freqresp, hsvd, lsim
from . import _flapkit

__all__ = [
    "StateSpace", "__version__", "identify", "n4sid", "moesp", "cva", "arx", "balred", "hsvd",
    "freqresp", "bode", "margins", "Margins", "analyze", "Analysis", "tune", "TuneResult",
    "simulate", "lsim", "to_scipy", "from_scipy", "load_afc", "save_afc",
]


def identify(u, y, fs: float, order: int = 0, *, method: str = "cva", horizon: int = 0,
             na: int = 0, nb: int = 1, nk: int = 1, detrend: bool = True,
             estimate_d: bool = True, stabilize: bool = True) -> StateSpace:
    """Identifies a model from the input u and output y sampled at fs Hz.

    method: "cva" (default), "n4sid" or "moesp" (subspace, `order` states, 0 = at the largest gap
    of the singular values; `horizon` block rows, 0 = default), or "arx" (`na` poles, `nb`
    numerator coefficients, `nk` samples of delay). The model's provenance holds the method,
    order, fit on the identification data and timing. (There is no prediction-error refinement
    in the library yet: MATLAB's ssest/pem have no counterpart here.)
    """
    return _flapkit._identify(u, y, float(fs), int(order), method, int(horizon), int(na),
                              int(nb), int(nk), bool(detrend), bool(estimate_d), bool(stabilize))


def n4sid(u, y, fs: float, order: int = 0, **kw) -> StateSpace:
    """identify(..., method="n4sid") (MATLAB's n4sid)."""
    return identify(u, y, fs, order, method="n4sid", **kw)


def moesp(u, y, fs: float, order: int = 0, **kw) -> StateSpace:
    """identify(..., method="moesp")."""
    return identify(u, y, fs, order, method="moesp", **kw)


def cva(u, y, fs: float, order: int = 0, **kw) -> StateSpace:
    """identify(..., method="cva")."""
    return identify(u, y, fs, order, method="cva", **kw)


def arx(u, y, fs: float, na: int, nb: int = 1, nk: int = 1, **kw) -> StateSpace:
    """identify(..., method="arx") (MATLAB's arx(data, [na nb nk]))."""
    return identify(u, y, fs, method="arx", na=na, nb=nb, nk=nk, **kw)


def balred(sys: StateSpace, order: int, *, method: str = "balanced",
           band: Optional[Sequence[float]] = None) -> StateSpace:
    """Balanced truncation to `order` states (MATLAB's balred).

    method "balanced" truncates; "matchdc" keeps the DC gain. band=(lo_hz, hi_hz) weights the
    reduction to that band (Enns' frequency-weighted balanced truncation).
    """
    b = None if band is None else (float(band[0]), float(band[1]))
    return _flapkit._balred(sys, int(order), method, b)


def bode(sys: StateSpace, hz):
    """(magnitude_db, phase_deg) at the frequencies hz (Hz); the phase is unwrapped."""
    mag, phase = _flapkit._bode(sys, hz)
    return _np.asarray(mag), _np.asarray(phase)


@dataclass
class Margins:
    """Stability margins of a loop gain L in negative feedback (docs/margins.md)."""
    gain_margin: Optional[float]
    gain_margin_db: Optional[float]
    gain_margin_hz: Optional[float]
    phase_margin_deg: Optional[float]
    phase_margin_hz: Optional[float]
    modulus_margin: float
    modulus_margin_hz: float
    delay_margin_samples: Optional[float]
    delay_margin_s: Optional[float]
    delay_margin_hz: Optional[float]
    closed_loop_stable: bool
    max_pole_radius: float
    closed_loop_poles: _np.ndarray
    gain_crossings: list = field(default_factory=list)
    phase_crossings: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    status: str = "success"
    message: str = ""


def _margins(d: dict) -> Margins:
    return Margins(**d)


def margins(L: StateSpace, *, certify: bool = True) -> Margins:
    """The full margins report of the loop gain L (negative feedback), as `flapkit margins`.

    Like python-control's stability_margins / MATLAB's allmargin: gain margin (factor and dB) at
    the phase crossing, phase margin at the gain crossing, modulus and delay margins, closed-loop
    stability and every crossing.
    """
    return _margins(_flapkit._margins(L, bool(certify)))


@dataclass
class Analysis:
    """The AFC analyzer's report (`flapkit analyze`): margins of L = -P Q, notches, poles."""
    margins: Margins
    harmonics: list
    peak_sensitivity_db: float
    peak_sensitivity_hz: float
    q: StateSpace
    loop: StateSpace
    sensitivity: StateSpace
    predicted: dict
    warnings: list


def _analysis(d: dict) -> Analysis:
    d = dict(d)
    d["margins"] = _margins(d["margins"])
    return Analysis(**d)


def analyze(plant: StateSpace, config: dict, *, band_hz: float = 0.5,
            model: Optional[StateSpace] = None) -> Analysis:
    """Analyzes the AFC configuration `config` (a flapkit.afc/1 dict) on `plant`."""
    return _analysis(_flapkit._analyze(plant, config, float(band_hz), model))


@dataclass
class TuneResult:
    config: dict          # flapkit.afc/1, with the analyzer's predictions
    feasible: bool
    violations: list
    worst_notch_db: float
    evaluations: int
    analyses: list        # one Analysis per plant
    warnings: list


def tune(plants, *, samples_per_cycle: Optional[float] = None,
         reference_hz: Optional[float] = None, harmonics=1, min_gm_db: float = 6.0,
         min_pm_deg: float = 45.0, min_modulus_margin: Optional[float] = None,
         max_notch_db: Optional[float] = -3.0, band_hz: float = 0.5,
         u_limit: Optional[float] = 1.0, scheme: str = "") -> TuneResult:
    """Tunes the AFC/HRS gains for one plant or a list of plants (robust), as `flapkit tune`.

    Give one of samples_per_cycle (N = fs / f_r) and reference_hz. harmonics: n (harmonics
    1..n) or a list of indices. Returns the result whether or not it is feasible; check
    `feasible` (the command exits 1 when it is not).
    """
    if isinstance(plants, StateSpace):
        plants = [plants]
    plants = list(plants)
    if (samples_per_cycle is None) == (reference_hz is None):
        raise ValueError("give one of samples_per_cycle and reference_hz")
    if not plants:
        raise ValueError("give at least one plant")
    n = float(samples_per_cycle) if samples_per_cycle is not None else plants[0].fs / float(reference_hz)
    idx = list(range(1, int(harmonics) + 1)) if _np.isscalar(harmonics) else [int(i) for i in harmonics]
    d = _flapkit._tune(plants, n, idx, float(min_gm_db), float(min_pm_deg), min_modulus_margin,
                       max_notch_db, float(band_hz), u_limit, scheme)
    d["analyses"] = [_analysis(a) for a in d["analyses"]]
    return TuneResult(**d)


def simulate(plant: StateSpace, config: dict, *, model: Optional[StateSpace] = None,
             lti: bool = False) -> dict:
    """Runs the adaptive law of `config` (its `simulation` section) on `plant`, as
    `flapkit simulate`; lti=True runs the LTI equivalent loop instead. Returns numpy arrays t,
    y_d, r, u, y, e, alpha, beta and rms_error, rms_u, max_abs_u, u_saturated_samples, warnings.
    """
    return _flapkit._simulate(plant, config, model, bool(lti))


def to_scipy(sys: StateSpace):
    """scipy.signal.StateSpace (discrete, dt = 1 / fs)."""
    import scipy.signal
    return scipy.signal.StateSpace(sys.A, sys.B, sys.C, _np.array([[sys.D]]), dt=sys.dt)


def from_scipy(s, fs: Optional[float] = None) -> StateSpace:
    """From a discrete scipy.signal.StateSpace or dlti (fs from its dt unless given)."""
    ss = s.to_ss() if not hasattr(s, "A") else s
    dt = getattr(ss, "dt", None)
    if fs is None:
        if dt is None or dt is True or dt is False:
            raise ValueError("the scipy system is not discrete with a sample time dt: give fs")
        fs = 1.0 / float(dt)
    D = _np.asarray(ss.D, dtype=float)
    if D.size != 1:
        raise ValueError("only single-input single-output systems")
    return StateSpace(ss.A, ss.B, ss.C, D.item(), fs)


StateSpace.to_scipy = to_scipy
StateSpace.from_scipy = staticmethod(from_scipy)


def load_afc(path: str) -> dict:
    """Reads a flapkit.afc/1 file (as written by flapkit tune -o) into a dict."""
    with open(path) as f:
        return _json.load(f)


def save_afc(config: dict, path: str) -> None:
    with open(path, "w") as f:
        _json.dump(config, f, indent=2)
        f.write("\n")
