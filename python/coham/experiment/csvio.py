"""CSV import and export of experiment data: one file per kind, named by its kind
(``rounds.csv``, ``misc.csv``, ``aws.csv``, ``pbws.csv``, ``alac.csv``, ``ams.csv``,
``preference.csv``, ``comments.csv``). An import is one transaction: any error (reported with
file, line and field) leaves the database as it was. Exports are written to temporary files and
renamed into place.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from pathlib import Path

from coham.errors import InputError
from coham.experiment.storage import ExperimentError, Store
from coham.io import write_text

#: Columns of each kind, in the order of an export; the import requires these exact names.
KINDS: dict[str, tuple[str, ...]] = {
    "rounds": ("subject", "day", "simulator", "round", "condition", "comparison", "flown"),
    "misc": ("subject", "day", "round", "point", "score"),
    "aws": ("subject", "day", "comparison", "condition", "metric", "score"),
    "pbws": ("subject", "day", "comparison", "category", "choice"),
    "alac": ("subject", "day", "comparison", "condition", "score"),
    "ams": ("subject", "day", "comparison", "experienced", "forward", "backward", "left", "right"),
    "preference": ("subject", "day", "comparison", "choice"),
    "comments": ("subject", "day", "comparison", "text"),
}
#: Import order: rounds before the ratings that refer to them.
ORDER = tuple(KINDS)


def _flag(value: str, field: str) -> bool:
    v = value.strip().lower()
    if v in ("1", "true", "yes", "y"):
        return True
    if v in ("0", "false", "no", "n"):
        return False
    raise ExperimentError(f"{field}: expected 1/0 (or true/false), got {value!r}")


def _apply(store: Store, kind: str, row: dict[str, str]) -> None:
    g = row.get
    if kind == "rounds":
        store.add_round(
            g("subject"),
            g("day"),
            g("round"),
            g("condition"),
            g("comparison") or None,
            flown=_flag(g("flown") or "1", "flown"),
            simulator=g("simulator") or "centrifuge",
        )
    elif kind == "misc":
        store.record_misc(g("subject"), g("day"), g("round"), g("point"), g("score"))
    elif kind == "aws":
        store.record_aws(g("subject"), g("day"), g("comparison"), g("condition"), g("metric"), g("score"))
    elif kind == "pbws":
        store.record_pbws(g("subject"), g("day"), g("comparison"), g("category"), g("choice"))
    elif kind == "alac":
        store.record_alac(g("subject"), g("day"), g("comparison"), g("condition"), g("score"))
    elif kind == "ams":
        store.record_ams(
            g("subject"),
            g("day"),
            g("comparison"),
            g("experienced"),
            **{d: g(d) for d in ("forward", "backward", "left", "right")},
        )
    elif kind == "preference":
        store.record_preference(g("subject"), g("day"), g("comparison"), g("choice"))
    elif kind == "comments":
        store.add_comment(g("subject"), g("day"), g("text"), g("comparison") or None)


def kind_of(path: Path) -> str:
    kind = path.stem
    if kind not in KINDS:
        raise InputError(f"{path}: unknown kind {kind!r}; name the file after one of: {', '.join(KINDS)}")
    return kind


def import_files(store: Store, paths: Iterable[str | Path]) -> dict[str, int]:
    """Import CSV files (a folder means every known kind in it) in one transaction.

    Returns rows imported per kind. On any error nothing is imported, and the error names the
    file, the line (counting the header as line 1) and the field.
    """
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            files += [p / f"{k}.csv" for k in ORDER if (p / f"{k}.csv").exists()]
        elif p.exists():
            files.append(p)
        else:
            raise InputError(f"{p}: no such file or folder")
    if not files:
        raise InputError("import: no CSV files found")
    files.sort(key=lambda f: ORDER.index(kind_of(f)))
    counts: dict[str, int] = {}
    with store.transaction():
        for f in files:
            kind = kind_of(f)
            with f.open(newline="") as fh:
                reader = csv.DictReader(fh)
                header = reader.fieldnames or []
                missing = [c for c in KINDS[kind] if c not in header]
                if missing:
                    raise InputError(
                        f"{f}: line 1: missing column(s) {', '.join(missing)}; "
                        f"expected {', '.join(KINDS[kind])}"
                    )
                for row in reader:
                    try:
                        _apply(store, kind, {k: (v or "").strip() for k, v in row.items() if k})
                    except ExperimentError as e:
                        raise InputError(f"{f}: line {reader.line_num}: {e}") from None
                    counts[kind] = counts.get(kind, 0) + 1
    return counts


def export_rows(store: Store) -> dict[str, list[dict[str, object]]]:
    """Every kind's rows, in the import format."""
    q = store.query
    base = "FROM {t} x JOIN session s ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id"
    return {
        "rounds": q(
            "SELECT j.code subject, s.day, s.simulator, r.number round, r.condition, "
            "COALESCE(r.comparison, '') comparison, r.flown FROM round r JOIN session s ON "
            "s.id = r.session_id JOIN subject j ON j.id = s.subject_id ORDER BY j.code, s.day, "
            "s.simulator, r.number"
        ),
        "misc": q(
            "SELECT j.code subject, s.day, r.number round, m.point, m.score FROM misc m JOIN round r "
            "ON r.id = m.round_id JOIN session s ON s.id = r.session_id JOIN subject j ON "
            "j.id = s.subject_id ORDER BY j.code, s.day, r.number, m.point"
        ),
        "aws": q(
            "SELECT j.code subject, s.day, x.comparison, x.condition, x.metric, x.score "
            + base.format(t="aws")
            + " ORDER BY 1, 2, 3, 5, 4"
        ),
        "pbws": q(
            "SELECT j.code subject, s.day, x.comparison, x.category, x.choice "
            + base.format(t="pbws")
            + " ORDER BY 1, 2, 3, 4"
        ),
        "alac": q(
            "SELECT j.code subject, s.day, x.comparison, x.condition, x.score "
            + base.format(t="alac")
            + " ORDER BY 1, 2, 3, 4"
        ),
        "ams": q(
            "SELECT j.code subject, s.day, x.comparison, x.experienced, x.forward, x.backward, "
            'x."left" AS "left", x."right" AS "right" ' + base.format(t="ams") + " ORDER BY 1, 2, 3"
        ),
        "preference": q(
            "SELECT j.code subject, s.day, x.comparison, x.choice "
            + base.format(t="preference")
            + " ORDER BY 1, 2, 3"
        ),
        "comments": q(
            "SELECT j.code subject, s.day, COALESCE(x.comparison, '') comparison, x.text "
            + base.format(t="comment")
            + " ORDER BY x.id"
        ),
    }


def to_csv(kind: str, rows: list[dict[str, object]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=KINDS[kind], lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def export_dir(store: Store, folder: str | Path) -> list[Path]:
    """Write every kind to ``folder/KIND.csv`` (each file atomically)."""
    folder = Path(folder)
    return [write_text(to_csv(k, rows), folder / f"{k}.csv") for k, rows in export_rows(store).items()]
