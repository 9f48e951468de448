"""Reading runs for the figures and the report."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from coham.errors import InputError
from coham.io import read_table

FILTERS = ("rm", "coham")
LABEL = {"rm": "Rocket Man", "coham": "COHAM"}
COLOR = {"rm": "#1f77b4", "coham": "#d62728", "true": "#444444", "lead": "#c51b8a", "lag": "#e6ab02"}


def load_run(run: str | Path | pd.DataFrame) -> pd.DataFrame:
    """A ``coham simulate`` run (file or DataFrame): flight columns plus ``rm_*`` and ``coham_*``."""
    df = run if isinstance(run, pd.DataFrame) else read_table(run)
    need = ["t_s", "nz_cg_g", "rm_theta_cabin_deg", "coham_theta_cabin_deg", "coham_g_lead_g"]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise InputError(
            f"{run if not isinstance(run, pd.DataFrame) else 'run'}: missing column(s) {', '.join(missing)}; "
            "expected the output of `coham simulate` (or `coham demo`)"
        )
    return df


def view(df: pd.DataFrame, name: str) -> pd.DataFrame:
    """One filter's columns without their prefix, with ``t_s``."""
    p = f"{name}_"
    return df[["t_s"]].assign(**{c[len(p) :]: df[c] for c in df.columns if c.startswith(p)})
