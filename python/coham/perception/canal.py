"""Semicircular canals (Telban & Cardullo 2005), per head axis, linear:

    omega_perceived / omega = tau_L tau_a s^2 / ((tau_L s + 1)(tau_S s + 1)(tau_a s + 1))

with the long time constant tau_L = 6.1 s (roll, x), 5.3 s (pitch, y), 10.2 s (yaw, z), the
short one tau_S = 0.1 s and adaptation tau_a = 30 s. Discretised by the bilinear (Tustin)
transform and run in the core (``perception::LinearCanal``, the filter
:func:`scipy.signal.lfilter` runs on :func:`scipy.signal.bilinear`'s coefficients), starting
adapted to the first sample (a run starts after the pilot has sat at its baseline long enough).

Thresholds (Benson, Hutt & Brown 1989, as tabulated by Telban & Cardullo 2005): yaw 1.5,
roll 2.04, pitch 2.07 deg/s. The parameters are the core's (``perception::CANAL_*``).
"""

from __future__ import annotations

import numpy as np

from coham import _core
from coham.perception.head import check_tilt_axis

#: Long time constants per head axis (x roll, y pitch, z yaw) [s] (Telban & Cardullo 2005).
TAU_LONG_S = tuple(_core.CANAL_TAU_LONG_S)
#: Short time constant [s].
TAU_SHORT_S = _core.CANAL_TAU_SHORT_S
#: Adaptation time constant [s].
TAU_ADAPT_S = _core.CANAL_TAU_ADAPT_S
#: Detection thresholds per head axis (x roll, y pitch, z yaw) [deg/s] (Benson et al. 1989).
THRESHOLD_DEG_S = tuple(_core.CANAL_THRESHOLD_DEG_S)


def transfer(tau_long_s: float, tau_short_s: float = TAU_SHORT_S, tau_adapt_s: float = TAU_ADAPT_S):
    """(numerator, denominator) of the canal transfer function in s (descending powers)."""
    num = [tau_long_s * tau_adapt_s, 0.0, 0.0]
    den = np.polymul(np.polymul([tau_long_s, 1.0], [tau_short_s, 1.0]), [tau_adapt_s, 1.0])
    return np.asarray(num, dtype=float), den


def canal(
    omega_rad_s: np.ndarray,
    dt_s: float,
    tau_long_s: float,
    adapted: bool = True,
    tau_short_s: float = TAU_SHORT_S,
    tau_adapt_s: float = TAU_ADAPT_S,
) -> np.ndarray:
    """Perceived angular velocity [rad/s] about one axis (``adapted``: the state starts in
    equilibrium with the first sample, so a constant input gives 0 throughout)."""
    x = np.ascontiguousarray(omega_rad_s, dtype=float)
    return _core.linear_canal(x, dt_s, tau_long_s, tau_short_s, tau_adapt_s, adapted)


def canals(
    omega_xyz: tuple[np.ndarray, np.ndarray, np.ndarray],
    dt_s: float,
    adapted: bool = True,
    params: dict[str, float] | None = None,
):
    """The three canals (head x, y, z), with the ``[perception]`` section's ``canal_*`` time
    constants where ``params`` gives them (the defaults otherwise)."""
    p = params or {}
    taus = [p.get(f"canal_tau_{a}_s", d) for a, d in zip(("roll", "pitch", "yaw"), TAU_LONG_S, strict=True)]
    short, adapt = p.get("canal_tau_short_s", TAU_SHORT_S), p.get("canal_tau_adapt_s", TAU_ADAPT_S)
    return tuple(canal(w, dt_s, tau, adapted, short, adapt) for w, tau in zip(omega_xyz, taus, strict=True))


def thresholds_deg_s(params: dict[str, float] | None = None) -> tuple[float, float, float]:
    """The detection thresholds (roll, pitch, yaw) [deg/s] of the ``[perception]`` section."""
    p = params or {}
    names = ("roll", "pitch", "yaw")
    return tuple(p.get(f"canal_threshold_{a}_deg_s", d) for a, d in zip(names, THRESHOLD_DEG_S, strict=True))


def cross_coupled_head_rad_s(
    theta_rad: np.ndarray, theta_dot_rad_s: np.ndarray, omega_rad_s: np.ndarray, dt_s: float, tilt_axis: str
):
    """The angular velocity that the cross-coupled (Coriolis) head acceleration alone would give,
    in head axes: the integral of Holly's Coriolis terms ``Omega theta_dot (0, cos, -sin)`` (Holly
    frame, docs/physics.md §6), mapped to head axes. Through :func:`canals` this is the perceived
    rotation about the axes that are not physically tilting (the cross-coupled illusion). The
    terms are the core's (``holly`` and ``head``, through ``_core.cabin_motion``)."""
    th = np.ascontiguousarray(theta_rad, dtype=float)
    zero = np.zeros_like(th)
    check_tilt_axis(tilt_axis)
    m = _core.cabin_motion(
        th,
        np.ascontiguousarray(np.broadcast_to(theta_dot_rad_s, th.shape), dtype=float),
        zero,
        np.ascontiguousarray(np.broadcast_to(omega_rad_s, th.shape), dtype=float),
        zero,
        1.0,
        0.0,
        tilt_axis,
    )
    alpha = (m[f"cross_coupled_head_{a}_rad_s2"] for a in "xyz")
    return tuple(cumulative_trapezoid(a, dt_s) for a in alpha)


def cumulative_trapezoid(y: np.ndarray, dx: float) -> np.ndarray:
    """``scipy.integrate.cumulative_trapezoid(y, dx=dx, initial=0.0)``, the same operations
    (``cumsum(dx * (y[1:] + y[:-1]) / 2)``), without importing ``scipy.integrate`` (0.4 s) into
    every command that summarises a run."""
    y = np.asarray(y, dtype=float)
    if y.size == 0:
        return y.copy()
    return np.concatenate(([0.0], np.cumsum(dx * (y[1:] + y[:-1]) / 2.0)))


def above_threshold(perceived_xyz, thresholds_deg_s=THRESHOLD_DEG_S) -> np.ndarray:
    """Samples where any axis's perceived rotation exceeds its threshold."""
    out = np.zeros(len(perceived_xyz[0]), dtype=bool)
    for p, th in zip(perceived_xyz, thresholds_deg_s, strict=True):
        out |= np.abs(np.degrees(p)) > th
    return out
