"""What happened to a log on its way through the cueing: faults, implausible samples, the input's
noise and whether it was conditioned, the share of samples at each drive limit, time beyond the
CAZ, and the warnings (with their fix) a user should read before sending the run to a drive.

:func:`input_report` computes it from a run (a ``coham cue`` output, or one filter's columns of a
simulate run) and the run's config; :func:`report_lines` turns it into the lines ``coham cue``,
``summary`` and ``compare`` print, one sentence per line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from coham import _core
from coham._core import FLAG_NAMES
from coham.filters import BY_NAME

#: Input noise is measured above this frequency [Hz]: above what a pilot commands and an aircraft
#: answers (about 1.5 Hz), with margin; where buffet and sensor noise live.
NOISE_BAND_HZ = 5.0
#: Nz noise [G RMS above NOISE_BAND_HZ] from which an unconditioned run is warned: the corpus's
#: quietest noisy log (0.005 G white at 200 Hz, 0.0046 G above 5 Hz) already puts Rocket Man's
#: cabin at the tilt acceleration limit on over a third of its samples (docs/corpus.md).
NZ_NOISE_WARN_G = 0.003
#: Stick noise [lbf RMS above NOISE_BAND_HZ] from which an unconditioned run is warned (tremor of
#: a few tenths of a lbf moves G_lead by hundredths of a G).
STICK_NOISE_WARN_LBF = 0.2
#: A share of samples at the tilt acceleration limit above this is chatter (issue floor: 2 %).
CHATTER_SHARE = 0.02
#: A sample is "at" a limit when within this fraction of it.
AT_LIMIT_REL = 1e-3

_BIT = {name: 1 << i for i, name in enumerate(FLAG_NAMES)}


def butter4_highpass_sos(cutoff_hz: float, fs_hz: float) -> list[list[float]]:
    """The fourth-order Butterworth high-pass of ``scipy.signal.butter(4, cutoff_hz, "highpass",
    fs=fs_hz, output="sos")``: bilinear transform with the cut-off pre-warped,
    ``k = tan(pi fc / fs)``, two sections ``(1 - q)^2 / (D + 2 (k^2 - 1) q + (1 - 2 zeta k + k^2)
    q^2)``, ``D = 1 + 2 zeta k + k^2``, with the damping ``zeta = sin(pi/8), sin(3 pi/8)`` of the
    analog poles (a test checks it against scipy)."""
    k = math.tan(math.pi * cutoff_hz / fs_hz)
    sos = []
    for zeta in (math.sin(math.pi / 8), math.sin(3 * math.pi / 8)):
        d = 1.0 + 2.0 * zeta * k + k * k
        sos.append(
            [1.0 / d, -2.0 / d, 1.0 / d, 1.0, 2.0 * (k * k - 1.0) / d, (1.0 - 2.0 * zeta * k + k * k) / d]
        )
    return sos


class _HighPassRms:
    """RMS of a signal above ``band_hz`` (fourth-order Butterworth high-pass, started settled on
    the first finite sample, its first second left out), fed chunk by chunk; None when the log
    is too slow to hold the band or shorter than two seconds."""

    def __init__(self, dt_s: float, band_hz: float = NOISE_BAND_HZ):
        self.fs = 1.0 / dt_s
        self.sos = butter4_highpass_sos(band_hz, self.fs) if band_hz < 0.45 * self.fs else None
        self.zi = None
        self.x0 = 0.0
        self.seen = 0
        self.sum_sq = 0.0
        self.count = 0

    def update(self, x: np.ndarray) -> None:
        x = np.asarray(x, dtype=float)
        x = x[np.isfinite(x)]
        if self.sos is None or x.size == 0:
            return
        if self.zi is None:
            self.x0 = float(x[0])
            self.zi = [[0.0, 0.0] for _ in self.sos]
        y, zf = _core.sosfilt(self.sos, np.ascontiguousarray(x - self.x0), self.zi)
        self.zi = zf
        skip = max(int(self.fs) - self.seen, 0)
        self.seen += x.size
        y = y[skip:]
        self.sum_sq += float(np.dot(y, y))
        self.count += y.size

    def result(self) -> float | None:
        if self.sos is None or self.seen < int(2 * self.fs) or self.count == 0:
            return None
        return float(np.sqrt(self.sum_sq / self.count))


def hf_rms(x: np.ndarray, dt_s: float, band_hz: float = NOISE_BAND_HZ) -> float | None:
    """RMS of ``x`` above ``band_hz`` (fourth-order Butterworth high-pass, settled on the first
    sample); None when the log is too slow to hold that band or too short."""
    acc = _HighPassRms(dt_s, band_hz)
    acc.update(x)
    return acc.result()


def _numbers(x: Any) -> Any:
    """A config as a provenance record keeps it, with ``"inf"``/``"-inf"``/``"nan"`` (strict
    JSON) back as floats."""
    if isinstance(x, dict):
        return {k: _numbers(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_numbers(v) for v in x]
    if isinstance(x, str) and x in ("inf", "-inf", "nan"):
        return float(x)
    return x


#: (label, column, the config's limit field, scale from the column to the limit's unit).
_LIMITS = (
    ("tilt acceleration", "cabin_acc_deg_s2", "tilt_acc_max_deg_s2", 1.0),
    ("tilt rate", "cabin_rate_deg_s", "tilt_rate_max_deg_s", 1.0),
    ("yaw acceleration", "omega_dot_centrifuge_rad_s2", "yaw_acc_max_deg_s2", 180 / math.pi),
    ("yaw rate", "omega_centrifuge_rad_s", "yaw_rate_max_deg_s", 180 / math.pi),
)


class InputReport:
    """:func:`input_report` fed a run's columns chunk by chunk (``update`` with a mapping of
    column name to array), so a run too large to hold is reported as it is written."""

    def __init__(self, dt_s: float, config: Mapping[str, Any] | None = None):
        self.dt = float(dt_s)
        self.config = _numbers(dict(config)) if config is not None else None
        self.n = 0
        self.nz_hf, self.stick_hf = _HighPassRms(dt_s), _HighPassRms(dt_s)
        self.counts = dict.fromkeys(("fault", "ramp", "fallback", "beyond", "high", "low"), 0)
        self.first: dict[str, float | None] = {"fault": None, "high": None}
        self.max_mismatch = 0.0
        self.nz_peak = -math.inf
        self.at = {}
        if self.config is not None:
            p = self.config.get("platform", {})
            self.at = {
                label: [col, float(p[field]), scale, 0]
                for label, col, field, scale in _LIMITS
                if field in p and math.isfinite(float(p[field]))
            }

    def _first(self, key: str, t: np.ndarray, mask: np.ndarray) -> None:
        if self.first[key] is None and mask.any():
            self.first[key] = float(t[np.flatnonzero(mask)[0]])

    def update(self, cols: Mapping[str, np.ndarray]) -> None:
        t = np.asarray(cols["t_s"], dtype=float)
        self.n += t.size
        nz = cols.get("nz_raw_g", cols.get("nz_g"))
        if nz is not None:
            self.nz_hf.update(nz)
        if cols.get("stick_pitch_lbf") is not None:
            self.stick_hf.update(cols["stick_pitch_lbf"])
        flags = (
            np.asarray(cols["status_flags"]).astype(np.uint32)
            if "status_flags" in cols
            else np.zeros(t.size, np.uint32)
        )
        fault = (flags & _BIT["input_fault"]) != 0
        self.counts["fault"] += int(fault.sum())
        self._first("fault", t, fault)
        self.counts["ramp"] += int(((flags & _BIT["safe_ramp"]) != 0).sum())
        self.counts["fallback"] += int(((flags & _BIT["filter_fallback"]) != 0).sum())
        mism = np.abs(np.asarray(cols["mismatch_deg"], dtype=float))
        caz = np.asarray(cols["caz_deg"], dtype=float) if "caz_deg" in cols else np.full(t.size, 5.0)
        self.max_mismatch = max(self.max_mismatch, float(mism.max()) if mism.size else 0.0)
        self.counts["beyond"] += int((mism > caz + 0.01).sum())
        if self.config is not None and nz is not None:
            il = self.config.get("input_limits", {})
            v = np.asarray(nz, dtype=float)
            if il and v.size:
                high, low = v > il["nz_max_g"], v < il["nz_min_g"]
                self.counts["high"] += int(high.sum())
                self.counts["low"] += int(low.sum())
                self._first("high", t, high)
                if np.isfinite(v).any():
                    self.nz_peak = max(self.nz_peak, float(np.nanmax(v)))
        for entry in self.at.values():
            col, lim, scale, _ = entry
            if col in cols:
                x = np.abs(np.asarray(cols[col], dtype=float)) * scale
                entry[3] += int((x >= (1 - AT_LIMIT_REL) * lim).sum())

    def result(self) -> dict[str, Any]:
        n = max(self.n, 1)
        rep: dict[str, Any] = {
            "samples": self.n,
            "rate_hz": 1.0 / self.dt if self.dt > 0 else None,
            "nz_noise_g": self.nz_hf.result(),
            "stick_noise_lbf": self.stick_hf.result(),
            "fault_samples": self.counts["fault"],
            "safe_ramp_samples": self.counts["ramp"],
            "first_fault_s": self.first["fault"],
            "filter_fallback_samples": self.counts["fallback"],
            "max_abs_mismatch_deg": self.max_mismatch,
            "time_beyond_caz_s": self.counts["beyond"] * self.dt,
            "at_limit_share": {label: e[3] / n for label, e in self.at.items()},
        }
        if self.config is None:
            return rep
        il = self.config.get("input_limits", {})
        if il:
            rep.update(
                nz_above_max_samples=self.counts["high"],
                nz_below_min_samples=self.counts["low"],
                first_nz_above_max_s=self.first["high"],
                nz_max_g=float(il["nz_max_g"]),
                nz_min_g=float(il["nz_min_g"]),
                nz_peak_g=self.nz_peak,
            )
        import coham._core as core

        try:
            rep["conditioning"] = dict(core.conditioning_info(self.config, self.dt))
        except (KeyError, TypeError, ValueError):
            rep["conditioning"] = None
        return rep


def input_report(run: pd.DataFrame, config: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The report of one run; ``config`` (the run's config dict, as its provenance keeps it)
    gives the drive limits, the input limits and the conditioning; without it those parts are
    left out."""
    t = run["t_s"].to_numpy(dtype=float)
    rep = InputReport(float((t[-1] - t[0]) / max(t.size - 1, 1)), config)
    rep.update({c: run[c].to_numpy() for c in run.columns})
    return rep.result()


def _paper(filter: str | None) -> bool:
    """Is ``filter`` one of the paper's (the registry's ``paper``), which auto conditioning
    leaves unconditioned?"""
    info = BY_NAME.get(filter) if filter else None
    return info is not None and info.paper


def warnings_of(rep: Mapping[str, Any], filter: str | None = None) -> list[str]:
    """The warnings of a report, each with its fix, one sentence each."""
    out = []
    cond = rep.get("conditioning") or {}
    conditioned = bool(cond.get("active"))
    chatter = rep.get("at_limit_share", {}).get("tilt acceleration", 0.0)
    noisy = (rep.get("nz_noise_g") or 0.0) >= NZ_NOISE_WARN_G or (
        rep.get("stick_noise_lbf") or 0.0
    ) >= STICK_NOISE_WARN_LBF
    if noisy and not conditioned:
        out.append(
            f"the input is noisy (Nz {_g(rep.get('nz_noise_g'))} G RMS, stick "
            f"{_g(rep.get('stick_noise_lbf'))} lbf RMS above {NOISE_BAND_HZ:g} Hz) and was not conditioned"
            f"{' (' + filter + ' runs in paper mode)' if _paper(filter) else ''}: "
            "the drives chase the noise; condition it with --conditioning on (config: [conditioning] "
            'mode = "on"; docs/conditioning.md)'
        )
    if chatter > CHATTER_SHARE:
        fix = (
            "lower [conditioning] nz_cutoff_hz and stick_cutoff_hz"
            if conditioned
            else "condition the input (--conditioning on)"
        )
        out.append(
            f"the cabin command sits at the tilt acceleration limit on {100 * chatter:.1f} % of the "
            f"samples (more than {100 * CHATTER_SHARE:g} %: it chatters, or the manoeuvres exceed "
            f"the drive); {fix}"
        )
    if rep.get("nz_above_max_samples"):
        out.append(
            f"{rep['nz_above_max_samples']:,} sample(s) have Nz above input_limits.nz_max_g = "
            f"{rep['nz_max_g']:g} G (first at t = {rep['first_nz_above_max_s']:g} s, peak "
            f"{rep['nz_peak_g']:.2f} G): they were treated as input faults, held and then ramped to "
            "the safe state; if the log's Nz is right, raise input_limits.nz_max_g"
        )
    if rep.get("nz_below_min_samples"):
        out.append(
            f"{rep['nz_below_min_samples']:,} sample(s) have Nz below input_limits.nz_min_g = "
            f"{rep['nz_min_g']:g} G: they were treated as input faults"
        )
    if rep.get("safe_ramp_samples"):
        out.append(
            f"the platform ramped to the safe state on {rep['safe_ramp_samples']:,} sample(s) "
            f"({rep['safe_ramp_samples'] / rep['rate_hz']:.2f} s) after input faults longer than "
            "input_limits.fault_hold_s"
        )
    if rep.get("filter_fallback_samples"):
        out.append(
            f"{filter or 'the filter'} fell back on {rep['filter_fallback_samples']:,} of "
            f"{rep['samples']:,} samples (status_flags bit {_BIT['filter_fallback'].bit_length() - 1}, "
            "filter_fallback): its own command was not used there (predictive: its solver did not "
            "converge; any filter: a non-finite command, the cabin held)"
        )
    return out


def _g(x: float | None) -> str:
    return "–" if x is None else f"{x:.3f}"


def report_lines(rep: Mapping[str, Any], filter: str | None = None) -> list[str]:
    """The human lines of a report (without the warnings: :func:`warnings_of`)."""
    lines = []
    noise = (
        f"Nz noise above {NOISE_BAND_HZ:g} Hz {_g(rep.get('nz_noise_g'))} G RMS, stick "
        f"{_g(rep.get('stick_noise_lbf'))} lbf RMS"
    )
    cond = rep.get("conditioning")
    if cond is None:
        c = "conditioning unknown (no config)"
    elif cond["active"]:
        c = (
            f"conditioned (Nz {cond['nz_cutoff_hz']:g} Hz, stick {cond['stick_cutoff_hz']:g} Hz, "
            f"delay {1000 * cond['nz_lag_s']:.0f} ms)"
        )
    else:
        c = "not conditioned" + (" (paper mode)" if _paper(filter) else "")
    rate = rep.get("rate_hz")
    lines.append(f"input: {rep['samples']:,} samples at {rate:g} Hz; {noise}; {c}")
    f = rep["fault_samples"]
    lines.append(
        "faults: none"
        if not f
        else f"faults: {f:,} sample(s) held as input faults (first at t = {rep['first_fault_s']:g} s), "
        f"{rep['safe_ramp_samples']:,} ramped to the safe state"
    )
    at = rep.get("at_limit_share", {})
    if at:
        lines.append(
            "drives: at the limit on "
            + ", ".join(f"{100 * v:.1f} % ({k})" for k, v in at.items())
            + " of the samples"
        )
    lines.append(
        f"CAZ: max |mismatch| {rep['max_abs_mismatch_deg']:.2f} deg, time beyond the CAZ "
        f"{rep['time_beyond_caz_s']:.2f} s"
    )
    return lines
