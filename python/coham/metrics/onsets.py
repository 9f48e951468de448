"""G onsets and G peaks: the excursions of a G trace above a threshold, found the same way by
every command (summary, compare, bound, figures, report).

An excursion is found by a Schmitt trigger, so noise on the trace does not split it or invent
one: it begins at the first sample above ``threshold + hysteresis / 2`` and ends at the first
sample below ``threshold - hysteresis / 2``; excursions shorter than ``min_duration_s`` are
dropped. With ``hysteresis = 0`` and ``min_duration_s = 0`` this is the plain "above the
threshold" of earlier versions. The defaults (0.1 G, 0.25 s) keep one sustained turn with
0.02 G of sensor noise one onset, and drop a trace that only grazes the threshold (the canyon
round's 1.5 G level turns); on the canyon round the onsets are then exactly the aircraft's G
peaks (tested).
"""

from __future__ import annotations

import numpy as np

#: Default width of the trigger's band [G] and shortest excursion kept [s].
HYSTERESIS_G = 0.1
MIN_DURATION_S = 0.25


def excursions(
    x: np.ndarray,
    threshold: float,
    hysteresis: float = HYSTERESIS_G,
    min_samples: int = 1,
) -> list[tuple[int, int]]:
    """``(start, stop)`` index spans (``stop`` exclusive) of the excursions of ``x`` above
    ``threshold``, by the Schmitt trigger described in the module docstring; spans shorter
    than ``min_samples`` are dropped."""
    x = np.asarray(x, dtype=float)
    if not (np.isfinite(threshold) and np.isfinite(hysteresis) and hysteresis >= 0):
        raise ValueError(
            f"excursions: expected a finite threshold and hysteresis >= 0, got {threshold}, {hysteresis}"
        )
    if hysteresis == 0:
        above = x > threshold
    else:
        # Each sample's state is that of the last level crossed: 1 above the upper level, 0
        # below the lower one, carried forward in between (NaN counts as below).
        up, down = x > threshold + hysteresis / 2, ~(x >= threshold - hysteresis / 2)
        marks = np.flatnonzero(up | down)
        last = np.full(x.size, -1, dtype=np.int64)
        last[marks] = marks
        last = np.maximum.accumulate(last) if x.size else last
        above = (last >= 0) & up[np.maximum(last, 0)]
    edges = np.flatnonzero(np.diff(np.concatenate(([0], above.astype(np.int8), [0]))))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= min_samples]


def _min_samples(t_s: np.ndarray, min_duration_s: float) -> int:
    if t_s.size < 2 or min_duration_s <= 0:
        return 1
    dt_s = (t_s[-1] - t_s[0]) / (t_s.size - 1)
    return max(1, int(np.ceil(min_duration_s / dt_s - 1e-9)))


def find_onsets(
    t_s: np.ndarray,
    g_sim_g: np.ndarray,
    onset_threshold_g: float = 1.5,
    pad_before_s: float = 2.0,
    pad_after_s: float = 3.0,
    hysteresis_g: float = HYSTERESIS_G,
    min_duration_s: float = MIN_DURATION_S,
) -> list[tuple[int, int, int]]:
    """Onset windows as ``(start, stop, peak)`` sample indices (``stop`` exclusive).

    Each excursion of ``g_sim_g`` above ``onset_threshold_g`` (see :func:`excursions`) is
    padded by ``pad_before_s`` and ``pad_after_s``, but never past the midpoint to the next or
    previous excursion, so close pulls stay separate onsets.
    """
    t_s = np.asarray(t_s, dtype=float)
    g_sim_g = np.asarray(g_sim_g, dtype=float)
    spans = excursions(g_sim_g, onset_threshold_g, hysteresis_g, _min_samples(t_s, min_duration_s))
    out = []
    for i, (a, b) in enumerate(spans):
        lo = int(np.searchsorted(t_s, t_s[a] - pad_before_s))
        hi = int(np.searchsorted(t_s, t_s[b - 1] + pad_after_s, side="right"))
        if i > 0:
            lo = max(lo, (spans[i - 1][1] + a) // 2)
        if i + 1 < len(spans):
            hi = min(hi, (b + spans[i + 1][0]) // 2)
        out.append((lo, hi, lo + int(np.argmax(g_sim_g[lo:hi]))))
    return out


def g_peaks(
    nz_g: np.ndarray,
    threshold_g: float = 2.0,
    hysteresis_g: float = HYSTERESIS_G,
    min_samples: int = 1,
) -> list[float]:
    """The peak of each excursion of ``nz_g`` above ``threshold_g`` (the aircraft's G peaks),
    in order, by the same trigger as the onsets."""
    nz_g = np.asarray(nz_g, dtype=float)
    return [float(nz_g[a:b].max()) for a, b in excursions(nz_g, threshold_g, hysteresis_g, min_samples)]
