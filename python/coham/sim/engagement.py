"""What was flown: pulls, reversals, push-overs and sustained holds measured in a run.

These read the aircraft's own response (``nz_cg_g``, ``bank_deg``), not the scenario's target,
so they say what a cueing filter was actually given. Used by the tests of the ``dogfight``
scenario and by ``tools/dogfight_stats.py`` (the statistics in ``docs/scenarios.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


def excursions(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` sample indices of each run of ``True`` in ``mask`` (stop exclusive)."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], np.asarray(mask, dtype=np.int8), [0]))))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


@dataclass(frozen=True)
class Pull:
    """One excursion of the aircraft's Nz above a threshold.

    Attributes
    ----------
    start_s, stop_s : float
        First sample above the threshold and the first one below it again [s].
    peak_g : float
        Highest Nz in it [G].
    turn_sign : float
        Sign of the mean bank angle in it: +1 right, -1 left (0 wings level).
    """

    start_s: float
    stop_s: float
    peak_g: float
    turn_sign: float


def pulls(df: pd.DataFrame, threshold_g: float = 2.0) -> list[Pull]:
    """The pulls of a run: excursions of ``nz_cg_g`` above ``threshold_g``, in order."""
    t, nz, bank = df.t_s.to_numpy(), df.nz_cg_g.to_numpy(), df.bank_deg.to_numpy()
    dt_s = float(t[1] - t[0])
    return [
        Pull(
            float(t[a]), float(t[a]) + (b - a) * dt_s, float(nz[a:b].max()), float(np.sign(bank[a:b].mean()))
        )
        for a, b in excursions(nz > threshold_g)
    ]


def reversals(flown: list[Pull], max_unload_s: float = 1.5) -> list[int]:
    """Indices ``i`` of the pulls that reverse the turn of pull ``i - 1``.

    A reversal: the turn sign flips between consecutive pulls and the Nz is below the pulls'
    threshold for less than ``max_unload_s`` [s] between them (a quick unload, then the
    re-pull the other way).
    """
    return [
        i
        for i in range(1, len(flown))
        if flown[i].turn_sign * flown[i - 1].turn_sign < 0
        and flown[i].start_s - flown[i - 1].stop_s < max_unload_s
    ]


def push_overs(
    df: pd.DataFrame, threshold_g: float = 0.5, lag_s: float = 0.5
) -> list[tuple[float, float, float]]:
    """``(start_s, min_nz_g, max_abs_bank_deg)`` of each push-over flown below ``threshold_g``.

    A push-over is a span where the scenario asks for less than 1 G (``nz_target_g < 1``);
    it counts when the aircraft's ``nz_cg_g`` goes below ``threshold_g`` in it or within
    ``lag_s`` [s] after it (the aircraft lags the target). The flown minimum and the largest
    bank angle while below ``threshold_g`` come with it (wings level: near 0). The brief
    undershoot below 1 G after a hard release from a turn is not a push-over.
    """
    t, nz, bank = df.t_s.to_numpy(), df.nz_cg_g.to_numpy(), df.bank_deg.to_numpy()
    dt_s = float(t[1] - t[0])
    lag = int(round(lag_s / dt_s))
    found = []
    for a, b in excursions(df.nz_target_g.to_numpy() < 1.0):
        span = slice(a, b + lag)
        low = nz[span] < threshold_g
        if low.any():
            found.append((float(t[a]), float(nz[span].min()), float(np.abs(bank[span][low]).max())))
    return found


def longest_above_s(df: pd.DataFrame, level_g: float) -> float:
    """Longest uninterrupted time with ``nz_cg_g`` at or above ``level_g`` [s]."""
    t = df.t_s.to_numpy()
    dt_s = float(t[1] - t[0])
    runs = excursions(df.nz_cg_g.to_numpy() >= level_g)
    return max(((b - a) * dt_s for a, b in runs), default=0.0)


def engagement_stats(df: pd.DataFrame, pull_threshold_g: float = 2.0) -> dict[str, float | list[float]]:
    """Summary of a run: duration, pulls and their G peaks, time above 6 G, reversals,
    push-overs, the longest hold at or above 8.5 G, and the airspeed and altitude ranges.

    Keys carry their units (``_s``, ``_g``, ``_kt``, ``_ft``); counts have none.
    """
    t, nz = df.t_s.to_numpy(), df.nz_cg_g.to_numpy()
    dt_s = float(t[1] - t[0])
    flown = pulls(df, pull_threshold_g)
    pushes = push_overs(df)
    return {
        "duration_s": float(t[-1] - t[0]),
        "pulls": len(flown),
        "g_peaks_g": [p.peak_g for p in flown],
        "max_nz_g": float(nz.max()),
        "min_nz_g": float(nz.min()),
        "time_above_6g_s": float(np.count_nonzero(nz > 6.0) * dt_s),
        "reversals": len(reversals(flown)),
        "push_overs": len(pushes),
        "longest_above_8_5g_s": longest_above_s(df, 8.5),
        "min_airspeed_kt": float(df.airspeed_true_kt.min()),
        "max_airspeed_kt": float(df.airspeed_true_kt.max()),
        "min_altitude_ft": float(df.altitude_ft.min()),
        "max_altitude_ft": float(df.altitude_ft.max()),
    }
