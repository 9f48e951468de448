"""Predicted sickness beside the measured MISC, round by round.

The paper's subjects flew the canyon round in Desdemona, several rounds per session, Rocket
Man and COHAM in the order of the session's comparisons, and rated MISC at points A and B of
each round. The shipped dataset holds those ratings but no motion recordings, so the prediction
here is made from *our* canyon round: the JSBSim F-16 flown by the pilot model once, cued by
Rocket Man and by COHAM on Desdemona's (assumed) limits. For every session the head motion of
its rounds is laid end to end in the session's own order of conditions, the SVC (IN1) model
runs over the whole session, and each round's predicted MSI is the model's value at the round's
end. What is compared is that number against the round's measured MISC (the higher of A and B).

The agreement reported (Spearman's rank correlation over all rated rounds, and the difference
between the conditions) is the honest use of it: the MSI is a population incidence of vomiting,
the MISC an individual's 0-10 rating, and the pilots' real flights differed from ours.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from coham.experiment.errors import ExperimentError
from coham.experiment.storage import Store


def _round_motion(
    scenario: str, platform: str, seed: int | None, conditions: tuple[str, ...] | None = None
) -> dict[str, tuple[pd.DataFrame, pd.DataFrame]]:
    """Head motion and cueing run of one round, per condition (``conditions``, default every
    study condition)."""
    from coham.config import default_config
    from coham.cueing import cue
    from coham.experiment.scales import STUDY_CONDITIONS as CONDITIONS
    from coham.filters import CONDITION_FILTER
    from coham.perception.head import head_columns
    from coham.sim import load_scenario, simulate

    df, _ = simulate(load_scenario(scenario), seed=seed, platform=platform, filters=("rocketman",))
    log = {"t_s": df["t_s"], "nz_g": df["nz_pilot_g"], "stick_pitch_lbf": df["stick_pitch_lbf"]}
    out = {}
    for condition in conditions if conditions is not None else CONDITIONS:
        cfg = default_config(platform, CONDITION_FILTER[condition])
        run = cue(log, config=cfg)
        meta = {"platform": {"name": platform, **cfg.to_dict()["platform"]}}
        motion, _ = head_columns(run, meta)
        out[condition] = (motion, run)
    return out


def _session_rows(store: Store) -> list[dict[str, Any]]:
    return store.query(
        "SELECT j.code subject, s.day, r.number, r.condition, MAX(m.score) misc "
        "FROM round r JOIN session s ON s.id = r.session_id JOIN subject j ON j.id = s.subject_id "
        "LEFT JOIN misc m ON m.round_id = r.id WHERE s.simulator = 'centrifuge' "
        "GROUP BY r.id ORDER BY j.code, s.day, r.number"
    )


def predicted_vs_measured(
    store: Store, scenario: str = "canyon", platform: str = "desdemona", seed: int | None = None
) -> dict[str, Any]:
    """Per rated round: the predicted MSI [%] at its end and the measured MISC; and the
    agreement (see the module docs). Rounds of conditions other than rm and coham are flown as
    rest (no motion is predicted for them) and not compared."""
    from scipy import stats

    from coham.experiment.scales import STUDY_CONDITIONS as CONDITIONS
    from coham.perception import perceive_motion

    rows = _session_rows(store)
    flown_conditions = tuple(c for c in CONDITIONS if any(r["condition"] == c for r in rows))
    if not flown_conditions:
        raise ExperimentError(
            "predicted-msi: the database has no centrifuge rounds of a cued condition "
            f"({', '.join(CONDITIONS)}); record or import rounds first"
        )
    motion = _round_motion(scenario, platform, seed, flown_conditions)
    sessions: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        sessions.setdefault((r["subject"], r["day"]), []).append(r)
    out_rows = []
    for (subject, day), rounds in sessions.items():
        flown = [r for r in rounds if r["condition"] in motion]
        if not flown:
            continue
        parts, runs, ends, t0 = [], [], [], 0.0
        for r in flown:
            m, run = motion[r["condition"]]
            dt = float(m["t_s"].iloc[1] - m["t_s"].iloc[0])
            parts.append(m.assign(t_s=m["t_s"] - m["t_s"].iloc[0] + t0))
            runs.append(run.assign(t_s=run["t_s"] - run["t_s"].iloc[0] + t0))
            t0 = float(parts[-1]["t_s"].iloc[-1]) + dt
            ends.append(sum(len(p) for p in parts) - 1)
        session_motion = pd.concat(parts, ignore_index=True)
        session_run = pd.concat(runs, ignore_index=True)
        p = perceive_motion(session_motion, "svc", run=session_run, tilt_axis="pitch")
        msi = p["msi_pct"].to_numpy()
        for r, end in zip(flown, ends, strict=True):
            out_rows.append(
                {
                    "subject": subject,
                    "day": day,
                    "round": int(r["number"]),
                    "condition": r["condition"],
                    "predicted_msi_pct": float(msi[end]),
                    "misc": None if r["misc"] is None else int(r["misc"]),
                }
            )
    table = pd.DataFrame(out_rows)
    rated = table.dropna(subset=["misc"])
    rho, p_value = (
        stats.spearmanr(rated["predicted_msi_pct"], rated["misc"]) if len(rated) > 2 else (np.nan, np.nan)
    )
    by_cond = {
        c: {
            "rounds": int(len(g)),
            "mean_predicted_msi_pct": float(g["predicted_msi_pct"].mean()),
            "mean_misc": float(g["misc"].mean()),
        }
        for c, g in rated.groupby("condition")
    }
    return {
        "scenario": scenario,
        "platform": platform,
        "rounds": table.to_dict(orient="records"),
        "spearman_rho": None if np.isnan(rho) else float(rho),
        "spearman_p": None if np.isnan(p_value) else float(p_value),
        "by_condition": by_cond,
        "note": (
            "predicted from our simulated canyon round (JSBSim F-16, pilot model), not the pilots' "
            "flights; MSI is a population incidence, MISC an individual rating: compare ranks and "
            "the difference between conditions, not values"
        ),
    }
