"""The golden cases' outputs, bit for bit, against the committed snapshots
(``testdata/golden/snapshots.csv``, written by ``make snapshots`` from the core; see
``crates/coham-core/tests/snapshots.rs``): through Python's ``coham.cue`` (every column in edge
units) and through the live server in lockstep (its commands in SI units, as the core gives
them). The C ABI is checked against the same file by ``examples/c/replay.c``."""

from __future__ import annotations

import csv

import coham
import numpy as np
import pandas as pd
import pytest
from coham.serve import Client

from tests.conftest import GOLDEN
from tests.test_serve import serve, stop

FNV_OFFSET, FNV_PRIME, MASK = 0xCBF29CE484222325, 0x100000001B3, (1 << 64) - 1


def fnv1a(data: bytes) -> int:
    """FNV-1a 64 (Fowler, Noll, Vo), as the core's snapshot test computes it."""
    h = FNV_OFFSET
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & MASK
    return h


def test_fnv1a_published_vectors():
    assert (fnv1a(b""), fnv1a(b"a"), fnv1a(b"foobar")) == (
        0xCBF29CE484222325,
        0xAF63DC4C8601EC8C,
        0x85944171F73967E8,
    )


def _snapshots() -> dict[tuple[str, str], dict[str, dict[str, str]]]:
    lines = [ln for ln in (GOLDEN / "snapshots.csv").read_text().splitlines() if not ln.startswith("#")]
    out: dict[tuple[str, str], dict[str, dict[str, str]]] = {}
    for row in csv.DictReader(lines):
        out.setdefault((row["case"], row["filter"]), {})[row["column"]] = row
    return out


SNAPSHOTS = _snapshots()
LOG = pd.read_csv(GOLDEN / "cue_pulls_rocketman.csv")[["t_s", "nz_g", "stick_pitch_lbf"]]


def _hash(values: np.ndarray, column: str) -> str:
    dtype = "<u4" if column == "status_flags" else "<f8"
    return f"{fnv1a(np.ascontiguousarray(values, dtype=dtype).tobytes()):016x}"


def test_every_case_and_filter_has_a_snapshot():
    platforms = {c.removeprefix("cue_pulls_") for c, _ in SNAPSHOTS}
    assert platforms == {"ideal", "desdemona"}
    assert {f for _, f in SNAPSHOTS} == set(coham.config.FILTERS)
    for (_, f), cols in SNAPSHOTS.items():
        assert set(cols) == {*coham._core.output_columns(f), "status_flags"}, f
        assert {r["samples"] for r in cols.values()} == {str(len(LOG))}


@pytest.mark.parametrize("case,filter", sorted(SNAPSHOTS))
def test_coham_cue_is_bit_identical_to_the_snapshot(case, filter):
    out = coham.cue(LOG, filter=filter, platform=case.removeprefix("cue_pulls_"))
    want = SNAPSHOTS[case, filter]
    changed = [c for c, row in want.items() if _hash(out[c].to_numpy(), c) != row["edge_fnv1a64"]]
    assert not changed, f"{case} {filter}: {changed} differ from the snapshot (make snapshots if on purpose)"


#: Output packet fields: the core's field of the same name (SI), and the flags.
PACKET_FIELDS = (
    "theta_cabin_rad",
    "cabin_rate_rad_s",
    "cabin_acc_rad_s2",
    "omega_centrifuge_rad_s",
    "omega_dot_centrifuge_rad_s2",
    "mismatch_rad",
    "g_sim_g",
)


@pytest.mark.parametrize("case,filter", sorted(SNAPSHOTS))
def test_the_server_in_lockstep_is_bit_identical_to_the_snapshot(case, filter):
    platform = case.removeprefix("cue_pulls_")
    proc, listen, send = serve(
        "--clock", "input", "--rate-hz", "50", "--filter", filter, "--platform", platform
    )
    with Client(("127.0.0.1", listen), ("127.0.0.1", send)) as c:
        outs = [c.step(r.t_s, r.nz_g, r.stick_pitch_lbf) for r in LOG.itertuples()]
    stop(proc)
    by_field = {row["field"]: row for row in SNAPSHOTS[case, filter].values()}
    changed = [
        f
        for f in PACKET_FIELDS
        if _hash(np.array([getattr(o, f) for o in outs]), f) != by_field[f]["si_fnv1a64"]
    ]
    flags = np.array([o.status_flags for o in outs])
    if _hash(flags, "status_flags") != SNAPSHOTS[case, filter]["status_flags"]["si_fnv1a64"]:
        changed.append("status_flags")
    assert not changed, f"{case} {filter}: the server's {changed} differ from the snapshot"
