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

from coham._core import FLAG_NAMES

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


def hf_rms(x: np.ndarray, dt_s: float, band_hz: float = NOISE_BAND_HZ) -> float | None:
    """RMS of ``x`` above ``band_hz`` (fourth-order Butterworth high-pass, settled on the first
    sample); None when the log is too slow to hold that band or too short."""
    from scipy import signal

    fs = 1.0 / dt_s
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if band_hz >= 0.45 * fs or x.size < int(2 * fs):
        return None
    sos = signal.butter(4, band_hz, btype="highpass", fs=fs, output="sos")
    y = signal.sosfilt(sos, x - x[0])
    skip = int(fs)  # the filter's start-up
    return float(np.sqrt(np.mean(y[skip:] ** 2)))


def _share(mask: np.ndarray) -> float:
    return float(np.mean(mask)) if mask.size else 0.0


def _first_time(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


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


def input_report(run: pd.DataFrame, config: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The report of one run; ``config`` (the run's config dict, as its provenance keeps it)
    gives the drive limits, the input limits and the conditioning; without it those parts are
    left out."""
    import coham._core as core

    t = run["t_s"].to_numpy(dtype=float)
    dt = float((t[-1] - t[0]) / max(t.size - 1, 1))
    flags = (
        run["status_flags"].to_numpy().astype(np.uint32)
        if "status_flags" in run
        else np.zeros(t.size, np.uint32)
    )
    rep: dict[str, Any] = {"samples": int(t.size), "rate_hz": 1.0 / dt if dt > 0 else None}
    nz = run["nz_raw_g"] if "nz_raw_g" in run else run.get("nz_g")
    rep["nz_noise_g"] = hf_rms(nz.to_numpy(dtype=float), dt) if nz is not None else None
    stick = run.get("stick_pitch_lbf")
    rep["stick_noise_lbf"] = hf_rms(stick.to_numpy(dtype=float), dt) if stick is not None else None
    fault = (flags & _BIT["input_fault"]) != 0
    ramp = (flags & _BIT["safe_ramp"]) != 0
    rep["fault_samples"] = int(fault.sum())
    rep["safe_ramp_samples"] = int(ramp.sum())
    rep["first_fault_s"] = _first_time(t, fault)
    rep["filter_fallback_samples"] = int(((flags & _BIT["filter_fallback"]) != 0).sum())
    mism = run["mismatch_deg"].to_numpy(dtype=float)
    caz = run["caz_deg"].to_numpy(dtype=float) if "caz_deg" in run else np.full(t.size, 5.0)
    beyond = np.abs(mism) > caz + 0.01
    rep["max_abs_mismatch_deg"] = float(np.max(np.abs(mism)))
    rep["time_beyond_caz_s"] = float(beyond.sum() * dt)
    rep["at_limit_share"] = {}
    if config is None:
        return rep
    config = _numbers(dict(config))
    il = config.get("input_limits", {})
    if nz is not None and il:
        v = nz.to_numpy(dtype=float)
        high = v > il["nz_max_g"]
        low = v < il["nz_min_g"]
        rep["nz_above_max_samples"] = int(high.sum())
        rep["nz_below_min_samples"] = int(low.sum())
        rep["first_nz_above_max_s"] = _first_time(t, high)
        rep["nz_max_g"], rep["nz_min_g"] = float(il["nz_max_g"]), float(il["nz_min_g"])
        rep["nz_peak_g"] = float(np.nanmax(v))
    try:
        rep["conditioning"] = dict(core.conditioning_info(dict(config), dt))
    except (KeyError, TypeError, ValueError):
        rep["conditioning"] = None
    p = config.get("platform", {})
    at = rep["at_limit_share"]
    pairs = (
        ("tilt acceleration", "cabin_acc_deg_s2", p.get("tilt_acc_max_deg_s2"), 1.0),
        ("tilt rate", "cabin_rate_deg_s", p.get("tilt_rate_max_deg_s"), 1.0),
        ("yaw acceleration", "omega_dot_centrifuge_rad_s2", p.get("yaw_acc_max_deg_s2"), 180 / math.pi),
        ("yaw rate", "omega_centrifuge_rad_s", p.get("yaw_rate_max_deg_s"), 180 / math.pi),
    )
    for label, col, lim, scale in pairs:
        if col in run and lim is not None and math.isfinite(lim):
            x = np.abs(run[col].to_numpy(dtype=float)) * scale
            at[label] = _share(x >= (1 - AT_LIMIT_REL) * lim)
    return rep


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
            f"{' (' + filter + ' runs in paper mode)' if filter in ('rocketman', 'coham') else ''}: "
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
            f"the filter fell back on {rep['filter_fallback_samples']:,} sample(s) (status bit "
            "filter_fallback: predictive's solver did not converge, or a non-finite command was "
            "replaced by holding the cabin)"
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
        c = "not conditioned" + (" (paper mode)" if filter in ("rocketman", "coham") else "")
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
