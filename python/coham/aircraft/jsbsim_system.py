"""The pilot model and the Nz law as a JSBSim ``<system>``, so that they run inside the engine's
frame instead of in Python between frames.

The equations are those of :class:`coham.aircraft.pilot.Pilot` and
:class:`coham.aircraft.fcs.NzLaw` (the readable reference), written operation for operation in
JSBSim's function language, so that both engines compute the same doubles (``tests/test_fly.py``
compares them sample for sample):

- forward-Euler integrators exactly as written there (``i += err * dt_s``);
- the discrete first-order lags ``y = a * y + (1 - a) * u`` with ``a = exp(-dt_s / tau_s)``, as a
  function reading its own previous output (JSBSim's ``lag_filter`` is the Tustin form: another
  filter);
- ``np.interp`` as a tree of ``ge`` tests over numpy's own formula ``slope * (x - x_j) + y_j``,
  ``slope = (y_j+1 - y_j) / (x_j+1 - x_j)`` (JSBSim's ``table`` rounds differently:
  ``(x - x_j) / span * (y_j+1 - y_j) + y_j``);
- ``math.radians`` / ``math.degrees`` as products with CPython's constants, and the adapter's
  unit scales (``pitch_deg = theta_rad * 180/pi``) applied where the Python loop applies them;
- sums and products in Python's order (JSBSim's ``sum`` adds from 0, its ``product``
  multiplies from 1: both exact), ``min``/``max`` as Python's (first argument on ties);
- every constant from :class:`~coham.aircraft.pilot.PilotGains`,
  :class:`~coham.aircraft.fcs.FcsGains` and the configuration's stick law, printed with
  ``repr`` (JSBSim's ``strtod`` reads back the same double); nothing is hand-copied.

**The frame.** ``FGFDMExec::Run`` runs Propagate (the state update) first, then the systems
(this one before the F-16's flight control, which JSBSim loads last), then Auxiliary (Nz,
alpha, qbar, true airspeed). The Python loop reads everything after ``run()``. The system reads
the Auxiliary values of the previous frame, which are the same, but the new Propagate state,
one step later. So what the pilot and the law take from the Propagate state (the vertical
load's ``cos(pitch)``/altitude/climb-rate terms, the bank, p and q) is computed at the *end* of
the channel, from this frame's state, and used in the next frame (:data:`LATCHED`): both
engines then see the same state.

**The inputs.** The host writes the target Nz, the turn sign and the tremor's standard normal
draw into :data:`INPUTS` when they change (``coham.sim.flight``: ~0.1 us per write; a JSBSim
``table`` on the frame number is searched linearly from its first row, tens of us per step
on a canyon round). The channel runs only while :data:`ENGAGED` is 1 (not while trimming);
:func:`engage` sets the initial state.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from coham.aircraft.fcs import ROLL_RATE_DEG_S, ROLL_STICK_LBF, FcsGains
from coham.aircraft.pilot import Pilot, PilotGains, inverse_stick_law
from coham.config import CueConfig
from coham.errors import ConfigError

# Property names are two levels deep: each write walks up to the root (listeners), ~12
# instructions a level.
#: On/off of the channel (0 while trimming).
ENGAGED = "coham/engaged"
#: Per-step inputs written by the host: (our field, property).
INPUTS: dict[str, str] = {
    "nz_target_g": "coham-input/nz-target-g",
    "turn_sign": "coham-input/turn-sign",
    "tremor_normal": "coham-input/tremor-normal",
}
#: Set once at engagement (after the trim): (our field, property).
REFERENCES: dict[str, str] = {
    "airspeed_kt": "coham-pilot/airspeed-ref-kt",
    "altitude_ft": "coham-pilot/altitude-ref-ft",
    "trim_throttle_norm": "coham-pilot/trim-throttle-norm",
}
#: Computed at the end of each frame from its Propagate state, used in the next one: (property,
#: what it holds, as the Python reference computes it from the adapter's state ``s``).
LATCHED: dict[str, str] = {
    "coham-last/vert-g": "Pilot.vertical_load_g(s)",
    "coham-last/bank-deg": 's["bank_deg"]',
    "coham-last/p-deg_s": 'math.degrees(s["p_rad_s"])',
    "coham-last/q-rad_sec": 's["q_rad_s"]',
}
#: What the host logs besides the aircraft's state: (our column, property). The commands are
#: the components' own names, so each is written once per frame.
OUTPUTS: dict[str, str] = {
    "stick_pitch_lbf": "coham-pilot/stick-pitch-lbf",
    "stick_roll_lbf": "coham-pilot/stick-roll-lbf",
    "throttle_norm": "fcs/throttle-cmd-norm",
    "elevator_norm": "fcs/elevator-cmd-norm",
    "aileron_norm": "fcs/aileron-cmd-norm",
}
#: ``Pilot._vert_recovering`` (the cap on the altitude hold's vertical load after a push-over);
#: :data:`NO_CAP_G` stands for ``None``.
VERT_RECOVERING = "coham-pilot/vert-recovering-g"
#: No cap: the largest double (``min(vert, NO_CAP_G)`` is ``vert``; adding a rate leaves it).
NO_CAP_G = sys.float_info.max
#: The pilot's and the law's states and their initial values (Pilot.__init__, NzLaw.reset).
INITIAL_STATE: dict[str, float] = {
    OUTPUTS["stick_pitch_lbf"]: 0.0,
    "coham-pilot/nz-integral-g-s": 0.0,
    "coham-pilot/airspeed-integral-kt-s": 0.0,
    "coham-pilot/tremor-lbf": 0.0,
    VERT_RECOVERING: NO_CAP_G,
    "coham-law/nz-command-filtered-g": 1.0,
    "coham-law/nz-integral-g-s": 0.0,
}

# The Python side's constants, evaluated as Python evaluates them.
_RAD_TO_DEG = 180.0 / math.pi  # math.degrees and the adapter's DEG scale
_DEG_TO_RAD = math.pi / 180.0  # math.radians

# JSBSim properties read in the frame (Auxiliary: the previous frame's, as the Python loop
# reads them) and at its end (Propagate: this frame's).
_NZ = "accelerations/Nz"
_VT = "velocities/vtrue-kts"
_ALPHA = "aero/alpha-rad"
_QBAR = "aero/qbar-psf"
_H, _HDOT, _PHI, _THETA, _P, _Q = (
    "position/h-sl-ft",
    "velocities/h-dot-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
)
_VERT, _BANK, _P_DEG, _Q_LAST = LATCHED


def _num(x: float, where: str) -> str:
    """``x`` as JSBSim reads it back to the same double (``repr``); non-finite refused."""
    x = float(x)
    if not math.isfinite(x):
        raise ConfigError(f"{where}: expected a finite number, got {x!r}")
    return repr(x)


def _v(x: float, where: str) -> str:
    return f"<v>{_num(x, where)}</v>"


def _p(name: str) -> str:
    return f"<p>{name}</p>"


def _op(tag: str, *args: str) -> str:
    return f"<{tag}>{''.join(args)}</{tag}>"


def _interp(
    x: str,
    xp: Sequence[float],
    fp: Sequence[float],
    where: str,
    at_least: float | None = None,
    below: float | None = None,
    mirrored: bool = False,
) -> str:
    """``np.interp(x, xp, fp)`` for a scalar ``x`` (numpy's ``arr_interp``): ``fp[0]`` below the
    table, ``fp[-1]`` from its last point on, else ``slope * (x - xp[j]) + fp[j]`` with
    ``slope = (fp[j+1] - fp[j]) / (xp[j+1] - xp[j])`` on the segment ``xp[j] <= x < xp[j+1]``
    (of repeated points, the last one's segment).

    The segment is found by a balanced tree of ``ge`` tests (two or three for the stick tables)
    instead of JSBSim's ``table``, whose interpolation rounds differently. ``at_least`` /
    ``below``: what the caller knows of ``x`` (``x >= at_least``, ``x < below``); segments that
    cannot hold it are left out.

    ``mirrored``: ``-np.interp(-x, xp, fp)`` instead, for ``x < 0`` of an odd law
    (``copysign(interp(|x|), x)``), as ``slope * (x - (-xp[j])) + (-fp[j])``: the same double,
    since IEEE rounding is symmetric (``-(s * ((-x) - a) + b) == s * (x + a) - b``), with
    ``le(x, -xp[j])`` for ``-x >= xp[j]``; ``at_least``/``below`` then bound ``-x``."""
    xp = [float(a) for a in xp]
    fp = [float(a) for a in fp]
    if len(xp) != len(fp) or not xp or any(b < a for a, b in zip(xp, xp[1:], strict=False)):
        raise ConfigError(f"{where}: expected a table of increasing x, got x = {xp}, y = {fp}")
    sign = -1.0 if mirrored else 1.0
    # Regions: (lower bound or None, value from there on), bounds distinct and increasing.
    regions: list[tuple[float | None, str]] = [(None, _v(sign * fp[0], where))]
    for j, xj in enumerate(xp):
        if j + 1 < len(xp) and xp[j + 1] == xj:
            continue  # a repeated point: its zero-width segment is never chosen
        if j + 1 == len(xp):
            value = _v(sign * fp[-1], where)
        else:
            slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xj)  # as numpy computes it
            value = _op(
                "sum",
                _op("product", _v(slope, where), _op("difference", x, _v(sign * xj, where))),
                _v(sign * fp[j], where),
            )
        regions.append((xj, value))
    upper = [lo for lo, _ in regions[1:]] + [None]  # each region's (exclusive) upper bound
    kept = [
        (lo, value)
        for (lo, value), hi in zip(regions, upper, strict=True)
        if not (at_least is not None and hi is not None and hi <= at_least)
        and not (below is not None and lo is not None and lo >= below)
    ]

    def tree(rs: list[tuple[float | None, str]]) -> str:
        if len(rs) == 1:
            return rs[0][1]
        m = len(rs) // 2
        bound = rs[m][0]
        test = _op("le", x, _v(-bound, where)) if mirrored else _op("ge", x, _v(bound, where))
        return _op("ifthen", test, tree(rs[m:]), tree(rs[:m]))

    return tree(kept)


def _odd_interp(x: str, xp: Sequence[float], fp: Sequence[float], where: str, at_zero: float) -> str:
    """``copysign(np.interp(abs(x), xp, fp), x)`` for ``x != 0``, ``at_zero`` for ``x == 0``
    (the roll stick laws, :mod:`coham.aircraft.fcs`), without ``abs`` and ``sign``."""
    return _op(
        "ifthen",
        _op("gt", x, _v(0.0, where)),
        _interp(x, xp, fp, where, at_least=0.0),
        _op(
            "ifthen",
            _op("lt", x, _v(0.0, where)),
            _interp(x, xp, fp, where, at_least=0.0, mirrored=True),
            _v(at_zero, where),
        ),
    )


def _component(
    name: str, expr: str, clip: tuple[float, float] | None = None, output: str | None = None
) -> str:
    lines = [f'<fcs_function name="{name}">', f"  <function>{expr}</function>"]
    if clip is not None:
        lo, hi = _num(clip[0], name), _num(clip[1], name)
        lines.append(f"  <clipto><min>{lo}</min><max>{hi}</max></clipto>")
    if output is not None:
        lines.append(f"  <output>{output}</output>")
    lines.append("</fcs_function>")
    return "\n".join("    " + line for line in lines)


def check_gains(gains: PilotGains | FcsGains, section: str) -> None:
    """Every gain a finite number (``section.field`` named otherwise), time constants positive."""
    for f in dataclasses.fields(gains):
        x = getattr(gains, f.name)
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise ConfigError(f"{section}.{f.name}: expected a finite number, got {x!r}")
        if f.name.endswith("tau_s") and not x > 0:
            raise ConfigError(f"{section}.{f.name}: expected a time constant > 0 s, got {x!r}")


def system_xml(
    config: CueConfig,
    dt_s: float,
    pilot_gains: PilotGains | None = None,
    fcs_gains: FcsGains | None = None,
    tremor: bool = False,
) -> str:
    """The ``<system>`` document of the pilot (:class:`~coham.aircraft.pilot.Pilot`) and the Nz
    law (:class:`~coham.aircraft.fcs.NzLaw`) at step ``dt_s``, with ``config``'s stick law.

    ``tremor``: the pilot adds the AR(1) stick tremor (as ``Pilot`` does with a seed and
    ``tremor_lbf > 0``), driven by the standard normal draw in ``INPUTS["tremor_normal"]``.
    Every gain is checked first (:class:`~coham.errors.ConfigError` naming the field).
    """
    pg = pilot_gains or PilotGains()
    fg = fcs_gains or FcsGains()
    check_gains(pg, "pilot")
    check_gains(fg, "fcs")
    if isinstance(dt_s, bool) or not isinstance(dt_s, int | float) or not (math.isfinite(dt_s) and dt_s > 0):
        raise ConfigError(f"dt_s: expected a step > 0 s, got {dt_s!r}")
    if not pg.push_bank_full_deg < pg.push_bank_none_deg:
        raise ConfigError(
            f"pilot.push_bank_full_deg: expected below push_bank_none_deg ({pg.push_bank_none_deg!r}), "
            f"got {pg.push_bank_full_deg!r}"
        )
    sx = np.asarray(config.stick_law.stick_pitch_lbf, dtype=float)
    sy = np.asarray(config.stick_law.nz_incremental_g, dtype=float)
    if not (np.all(np.isfinite(sx)) and np.all(np.isfinite(sy))):
        raise ConfigError(f"stick_law: expected finite numbers, got {sx.tolist()} -> {sy.tolist()}")
    (aft_x, aft_y), (fwd_x, fwd_y), zero_lbf = inverse_stick_law(sx, sy)
    a_nm = math.exp(-dt_s / pg.neuromuscular_tau_s)  # Pilot._a_nm
    a_pre = math.exp(-dt_s / fg.prefilter_tau_s)  # NzLaw._a_pre
    # tremor_lbf * sqrt(1 - 0.95**2), the product Pilot.step evaluates first.
    tremor_gain_lbf = pg.tremor_lbf * math.sqrt(1 - 0.95**2)
    P, V, op = _p, _v, _op
    c: list[str] = []

    # --- Pilot.step ------------------------------------------------------------------------
    w = "pilot"
    nz_target = P(INPUTS["nz_target_g"])
    push = op("lt", nz_target, V(1.0, w))  # a push-over: below what level flight needs
    vert = P(_VERT)
    # Pilot._vert_recovering, NO_CAP_G for None: the cap grows by recovery_rate_g_s * dt_s a
    # step from where the push ended (NO_CAP_G + that is NO_CAP_G: no cap).
    cap = op("sum", P(VERT_RECOVERING), V(pg.recovery_rate_g_s * dt_s, "pilot.recovery_rate_g_s"))
    c.append(_component("coham-pilot/vert-held-g", op("min", vert, cap)))  # min(vert, cap)
    held = P("coham-pilot/vert-held-g")
    full, none = pg.push_bank_full_deg, pg.push_bank_none_deg
    weight = op(  # min(max((none - |bank|) / (none - full), 0), 1)
        "min",
        op(
            "max",
            op(
                "quotient",
                op("difference", V(none, "pilot.push_bank_none_deg"), op("abs", P(_BANK))),
                V(none - full, "pilot.push_bank_full_deg"),
            ),
            V(0.0, w),
        ),
        V(1.0, w),
    )
    c.append(
        _component(
            "coham-pilot/nz-goal-g",  # push: 1 - w * (1 - target); else max(target, vert)
            op(
                "ifthen",
                push,
                op("difference", V(1.0, w), op("product", weight, op("difference", V(1.0, w), nz_target))),
                op("max", nz_target, held),
            ),
        )
    )
    goal = P("coham-pilot/nz-goal-g")
    # The next cap: the push's Nz goal; after it, the cap while the altitude hold asks for
    # more (compared with the vertical load before the cap), else none.
    c.append(
        _component(
            VERT_RECOVERING,
            op("ifthen", push, goal, op("ifthen", op("gt", vert, cap), cap, V(NO_CAP_G, w))),
        )
    )
    err = op("difference", goal, P(_NZ))  # the Nz error
    integral = P("coham-pilot/nz-integral-g-s")
    c.append(
        _component("coham-pilot/nz-integral-g-s", op("sum", integral, op("product", err, V(dt_s, "dt_s"))))
    )
    c.append(_component("coham-pilot/nz-increment-g", op("difference", goal, V(1.0, w))))
    inc = P("coham-pilot/nz-increment-g")
    feedforward = op(  # Pilot.feedforward_lbf: the inverse stick table, per side
        "ifthen",
        op("gt", inc, V(0.0, w)),
        _interp(inc, aft_x, aft_y, "stick_law (inverse, aft)", at_least=0.0),
        op(
            "ifthen",
            op("lt", inc, V(0.0, w)),
            _interp(inc, fwd_x, fwd_y, "stick_law (inverse, forward)", below=0.0),
            V(zero_lbf, "stick_law"),
        ),
    )
    demand = [
        feedforward,
        op("product", V(pg.kp_lbf_per_g, "pilot.kp_lbf_per_g"), err),
        op("product", V(pg.ki_lbf_per_g_s, "pilot.ki_lbf_per_g_s"), integral),
    ]
    if tremor and pg.tremor_lbf > 0:
        c.append(
            _component(
                "coham-pilot/tremor-lbf",  # AR(1): 0.95 * tremor + tremor_lbf * sqrt(1 - 0.95^2) * n
                op(
                    "sum",
                    op("product", V(0.95, w), P("coham-pilot/tremor-lbf")),
                    op("product", V(tremor_gain_lbf, "pilot.tremor_lbf"), P(INPUTS["tremor_normal"])),
                ),
            )
        )
        demand.append(P("coham-pilot/tremor-lbf"))
    c.append(
        _component(
            OUTPUTS["stick_pitch_lbf"],  # neuromuscular lag: a * stick + (1 - a) * demand
            op(
                "sum",
                op("product", V(a_nm, "pilot.neuromuscular_tau_s"), P(OUTPUTS["stick_pitch_lbf"])),
                op("product", V(1.0 - a_nm, "pilot.neuromuscular_tau_s"), op("sum", *demand)),
            ),
        )
    )
    bank_goal = op(  # push: wings level; else degrees(acos(clip(vert / nz_goal, -1, 1))) * turn
        "ifthen",
        push,
        V(0.0, w),
        op(
            "product",
            op("acos", op("min", op("max", op("quotient", held, goal), V(-1.0, w)), V(1.0, w))),
            V(_RAD_TO_DEG, w),
            P(INPUTS["turn_sign"]),
        ),
    )
    c.append(
        _component(
            "coham-pilot/roll-rate-cmd-deg_s",  # k_bank * (bank_goal - bank), within +-180 deg/s
            op(
                "product",
                V(pg.k_bank_deg_s_per_deg, "pilot.k_bank_deg_s_per_deg"),
                op("difference", bank_goal, P(_BANK)),
            ),
            clip=(-180.0, 180.0),
        )
    )
    c.append(
        _component(
            OUTPUTS["stick_roll_lbf"],  # fcs.roll_stick_for_rate_lbf
            _odd_interp(
                P("coham-pilot/roll-rate-cmd-deg_s"),
                ROLL_RATE_DEG_S[1:],
                ROLL_STICK_LBF[1:],
                "fcs.ROLL_RATE_DEG_S",
                0.0,
            ),
        )
    )
    dv = op("difference", P(REFERENCES["airspeed_kt"]), P(_VT))  # the airspeed error
    integral_v = P("coham-pilot/airspeed-integral-kt-s")
    c.append(
        _component(
            "coham-pilot/airspeed-integral-kt-s",
            op("sum", integral_v, op("product", dv, V(dt_s, "dt_s"))),
            clip=(-100.0, 100.0),
        )
    )
    c.append(
        _component(
            OUTPUTS["throttle_norm"],  # trim + k * dv + ki * integral, within 0-1
            op(
                "sum",
                P(REFERENCES["trim_throttle_norm"]),
                op("product", V(pg.k_thr_per_kt, "pilot.k_thr_per_kt"), dv),
                op("product", V(pg.ki_thr_per_kt_s, "pilot.ki_thr_per_kt_s"), integral_v),
            ),
            clip=(0.0, 1.0),
        )
    )

    # --- NzLaw.step --------------------------------------------------------------------------
    w = "fcs"
    nz_command = op(  # NzLaw.nz_command_g: 1 + the stick table, within the +9/-3 G limits
        "min",
        op(
            "max",
            op("sum", V(1.0, w), _interp(P(OUTPUTS["stick_pitch_lbf"]), sx, sy, "stick_law")),
            V(fg.nz_min_g, "fcs.nz_min_g"),
        ),
        V(fg.nz_max_g, "fcs.nz_max_g"),
    )
    filtered = P("coham-law/nz-command-filtered-g")
    c.append(
        _component(
            "coham-law/nz-command-filtered-g",  # prefilter: a * f + (1 - a) * cmd
            op(
                "sum",
                op("product", V(a_pre, "fcs.prefilter_tau_s"), filtered),
                op("product", V(1.0 - a_pre, "fcs.prefilter_tau_s"), nz_command),
            ),
        )
    )
    c.append(_component("coham-law/nz-error-g", op("difference", filtered, P(_NZ))))
    err = P("coham-law/nz-error-g")
    integral = P("coham-law/nz-integral-g-s")
    sched = op("quotient", V(fg.qbar_ref_psf, "fcs.qbar_ref_psf"), op("max", P(_QBAR), V(50.0, w)))
    pid = op(  # kp * err + ki * integral
        "sum",
        op("product", V(fg.kp_per_g, "fcs.kp_per_g"), err),
        op("product", V(fg.ki_per_g_s, "fcs.ki_per_g_s"), integral),
    )
    damping = op("product", V(fg.kq_s, "fcs.kq_s"), P(_Q_LAST))  # kq * q
    alpha_deg = op("product", P(_ALPHA), V(_RAD_TO_DEG, w))
    lim = V(fg.alpha_limit_deg, "fcs.alpha_limit_deg")
    # elevator = -pitch_up, pitch_up = sched * (pid - damping) [- k_alpha * (alpha - limit)]:
    # -(s * (a - b)) is s * (b - a) and -(u - v) is v - u, exactly (IEEE rounding is symmetric).
    c.append(
        _component(
            OUTPUTS["elevator_norm"],
            op(
                "ifthen",
                op("gt", alpha_deg, lim),
                op(
                    "difference",
                    op(
                        "product",
                        V(fg.k_alpha_per_deg, "fcs.k_alpha_per_deg"),
                        op("difference", alpha_deg, lim),
                    ),
                    op("product", sched, op("difference", pid, damping)),
                ),
                op("product", sched, op("difference", damping, pid)),
            ),
            clip=(-1.0, 1.0),
        )
    )
    el = P(OUTPUTS["elevator_norm"])
    # Anti-windup, NzLaw.step's `-1 < el < 1 or (el >= 1) == (err > 0)` as nested tests, on the
    # clamped elevator: clamping to [-1, 1] keeps both tests' outcomes.
    winding_ok = op(
        "ifthen",
        op("ge", el, V(1.0, w)),
        op("gt", err, V(0.0, w)),
        op("ifthen", op("gt", el, V(-1.0, w)), V(1.0, w), op("not", op("gt", err, V(0.0, w)))),
    )
    c.append(
        _component(
            "coham-law/nz-integral-g-s",
            op("ifthen", winding_ok, op("sum", integral, op("product", err, V(dt_s, "dt_s"))), integral),
        )
    )
    c.append(
        _component(
            "coham-law/roll-rate-cmd-deg_s",  # copysign(interp(|stick|), stick)
            _odd_interp(
                P(OUTPUTS["stick_roll_lbf"]),
                ROLL_STICK_LBF,
                ROLL_RATE_DEG_S,
                "fcs.ROLL_STICK_LBF",
                float(np.interp(0.0, ROLL_STICK_LBF, ROLL_RATE_DEG_S)),
            ),
        )
    )
    p_cmd = P("coham-law/roll-rate-cmd-deg_s")
    c.append(
        _component(
            OUTPUTS["aileron_norm"],  # k_ff * p_cmd + k * (p_cmd - p), within +-1
            op(
                "sum",
                op("product", V(fg.k_roll_ff_per_deg_s, "fcs.k_roll_ff_per_deg_s"), p_cmd),
                op(
                    "product",
                    V(fg.k_roll_per_deg_s, "fcs.k_roll_per_deg_s"),
                    op("difference", p_cmd, P(_P_DEG)),
                ),
            ),
            clip=(-1.0, 1.0),
        )
    )

    # --- this frame's Propagate state, for the next frame (LATCHED) ---------------------------
    theta = op("product", P(_THETA), V(_RAD_TO_DEG, "pilot"), V(_DEG_TO_RAD, "pilot"))  # radians(pitch_deg)
    c.append(
        _component(
            _VERT,  # Pilot.vertical_load_g: cos(theta) + k_alt * (h_ref - h) - k_alt_rate * climb_rate
            op(
                "difference",
                op(
                    "sum",
                    op("cos", theta),
                    op(
                        "product",
                        V(pg.k_alt_per_ft, "pilot.k_alt_per_ft"),
                        op("difference", P(REFERENCES["altitude_ft"]), P(_H)),
                    ),
                ),
                op("product", V(pg.k_alt_rate_per_ft_s, "pilot.k_alt_rate_per_ft_s"), P(_HDOT)),
            ),
        )
    )
    c.append(_component(_BANK, op("product", P(_PHI), V(_RAD_TO_DEG, "pilot"))))
    c.append(_component(_P_DEG, op("product", P(_P), V(_RAD_TO_DEG, "fcs"))))
    c.append(_component(_Q_LAST, P(_Q)))

    declared = [ENGAGED, *INPUTS.values(), *REFERENCES.values(), *LATCHED, *INITIAL_STATE]
    interface = "\n".join(f'  <property value="0">{name}</property>' for name in declared)
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- Generated by coham.aircraft.jsbsim_system for dt_s = {dt_s!r}: the pilot model and "
        "Nz law of coham.aircraft.pilot and coham.aircraft.fcs. -->\n"
        '<system name="coham pilot and Nz law">\n'
        f"{interface}\n"
        f'  <channel name="coham pilot and Nz law" execute="{ENGAGED}">\n'
        + "\n".join(c)
        + "\n  </channel>\n</system>\n"
    )


def engage(node: Callable[[str], Any], pilot: Pilot, trim_throttle_norm: float, s: dict[str, float]) -> None:
    """Hand the trimmed aircraft to the system: the pilot's references (``pilot``'s airspeed and
    altitude, the trim throttle), the initial states (:data:`INITIAL_STATE`, as ``Pilot`` and
    ``NzLaw`` start), :data:`LATCHED` from the trimmed state ``s`` (the adapter's fields: what
    the Python loop's first step reads, computed by the reference's own expressions), then
    :data:`ENGAGED` = 1. ``node(prop)`` returns a property node."""
    refs = {"airspeed_kt": pilot.v_ref, "altitude_ft": pilot.h_ref, "trim_throttle_norm": trim_throttle_norm}
    for field, prop in REFERENCES.items():
        node(prop).set_double_value(float(_num(refs[field], field)))
    for prop, value in INITIAL_STATE.items():
        node(prop).set_double_value(value)
    latched = {
        _VERT: pilot.vertical_load_g(s),
        _BANK: s["bank_deg"],
        _P_DEG: math.degrees(s["p_rad_s"]),
        _Q_LAST: s["q_rad_s"],
    }
    for prop, value in latched.items():
        node(prop).set_double_value(value)
    node(ENGAGED).set_double_value(1.0)
