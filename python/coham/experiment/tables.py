"""The paper's tables from an experiment database, and their totals.

"best" columns follow the paper: for every score lower is better, so the condition with the
lower score is best, "-" when equal. Tables render to the terminal (rich), Markdown, CSV and
LaTeX (booktabs).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Any

from coham.experiment import scales
from coham.experiment.storage import Store

C = scales.PAPER_LABEL  # rm -> C1, coham -> C2


@dataclass
class TableData:
    """A rendered-agnostic table: header, body rows and footer rows of strings."""

    name: str
    title: str
    columns: list[str]
    rows: list[list[str]]
    footer: list[list[str]] = field(default_factory=list)


def _best(a: int | None, b: int | None) -> str:
    if a is None or b is None or a == b:
        return "-"
    return C["rm"] if a < b else C["coham"]


def _sessions(store: Store) -> list[dict[str, Any]]:
    return store.query(
        "SELECT s.id, j.code subject, s.day, s.aborted, s.aborted_after_round FROM session s "
        "JOIN subject j ON j.id = s.subject_id WHERE s.simulator = 'centrifuge' ORDER BY j.code, s.day"
    )


def _order(store: Store, session_id: int, comparison: str) -> list[str]:
    return store.comparison_order(session_id, comparison)


def _chosen(order: list[str], choice: str) -> str | None:
    """Map a questionnaire answer (first/second) to the condition flown in that position."""
    if choice in ("first", "second") and len(order) >= 2:
        return order[0 if choice == "first" else 1]
    return None


def _condition_label(condition: str) -> str:
    """The paper's label (C1, C2), else the label of the filter the condition names."""
    from coham.filters import CONDITION_FILTER, info

    return C.get(condition) or info(CONDITION_FILTER[condition]).label


def misc_tables(store: Store) -> tuple[list[TableData], dict[str, dict[str, int]]]:
    rows = store.query(
        "SELECT j.code subject, s.day, r.number, r.condition, r.comparison, r.flown, "
        "MAX(CASE WHEN m.point = 'A' THEN m.score END) a, MAX(CASE WHEN m.point = 'B' THEN m.score END) b "
        "FROM round r JOIN session s ON s.id = r.session_id JOIN subject j ON j.id = s.subject_id "
        "LEFT JOIN misc m ON m.round_id = r.id WHERE s.simulator = 'centrifuge' "
        "GROUP BY r.id ORDER BY j.code, s.day, r.number"
    )
    days = sorted({r["day"] for r in rows})
    max_round = max((r["number"] for r in rows), default=0)
    grid = TableData(
        "misc",
        "MISC scores per round, A / B (star: no rating given)",
        ["subject", "day"] + [f"round {i + 1}" for i in range(max_round)],
        [],
    )
    for key in sorted({(r["subject"], r["day"]) for r in rows}):
        cells = ["" for _ in range(max_round)]
        for r in rows:
            if (r["subject"], r["day"]) == key:
                tag = C.get(r["condition"], r["condition"]) + (
                    f" {r['comparison']}" if r["comparison"] else ""
                )
                a = "*" if r["a"] is None else str(r["a"])
                b = "*" if r["b"] is None else str(r["b"])
                cells[r["number"] - 1] = f"{tag}: {a} / {b}"
        grid.rows.append([key[0], key[1], *cells])
    totals: dict[str, dict[str, int]] = {}
    # The paper's two conditions always; any other study condition rated in this database after.
    others = [c for c in scales.STUDY_CONDITIONS if c not in scales.PAPER_CONDITIONS]
    shown = (*scales.PAPER_CONDITIONS, *(c for c in others if any(r["condition"] == c for r in rows)))
    for cond in shown:
        mine = [r for r in rows if r["condition"] == cond]
        score = lambda rs: sum((r["a"] or 0) + (r["b"] or 0) for r in rs)  # noqa: E731
        t = {"all": score(mine)}
        for d in days:
            t[d] = score([r for r in mine if r["day"] == d])
        for comp in scales.COMPARISONS:
            t[comp] = score([r for r in mine if r["comparison"] == comp])
        t["rounds"] = len(mine)
        t["ratings"] = sum((r["a"] is not None) + (r["b"] is not None) for r in mine)
        totals[cond] = t
    keys = ["all", *days, *scales.COMPARISONS, "rounds", "ratings"]
    tot = TableData(
        "misc_totals",
        "MISC totals per condition (sum of A and B ratings)",
        ["condition", *keys],
        [[f"{_condition_label(c)} ({c})", *(str(totals[c][k]) for k in keys)] for c in shown],
    )
    return [grid, tot], totals


def _scored(store: Store, table: str, metric_col: str | None, metrics: tuple[str, ...]):
    """score[(metric, subject, comparison, condition)] for AWS/ALAC."""
    sel = f"x.{metric_col}" if metric_col else "'alac'"
    rows = store.query(
        f"SELECT j.code subject, {sel} metric, x.comparison, x.condition, x.score FROM {table} x "
        "JOIN session s ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id"
    )
    return {(r["metric"], r["subject"], r["comparison"], r["condition"]): r["score"] for r in rows}


def _rated_table(name: str, title: str, scores: dict, metrics: tuple[str, ...], label: str):
    subjects = sorted({k[1] for k in scores})
    t = TableData(
        name, title, [label, "subject", "R1 C1", "R1 C2", "R2 C1", "R2 C2", "best R1", "best R2"], []
    )
    sums = {(comp, cond): 0 for comp in scales.COMPARISONS for cond in scales.PAPER_CONDITIONS}
    for m in metrics:
        for i, s in enumerate(subjects):
            vals = {
                (comp, cond): scores.get((m, s, comp, cond))
                for comp in scales.COMPARISONS
                for cond in scales.PAPER_CONDITIONS
            }
            for k, v in vals.items():
                sums[k] += v or 0
            cells = ["" if v is None else str(v) for v in vals.values()]
            bests = [_best(vals[(comp, "rm")], vals[(comp, "coham")]) for comp in scales.COMPARISONS]
            t.rows.append([m if i == 0 else "", s, *cells, *bests])
    totals = {
        comp: {cond: sums[(comp, cond)] for cond in scales.PAPER_CONDITIONS} for comp in scales.COMPARISONS
    }
    t.footer.append(
        [
            "total",
            "",
            *(str(v) for v in sums.values()),
            *(_best(totals[c]["rm"], totals[c]["coham"]) for c in scales.COMPARISONS),
        ]
    )
    t.footer.append(
        [
            "per comparison",
            "",
            str(sum(totals["R1"].values())),
            "",
            str(sum(totals["R2"].values())),
            "",
            "",
            "",
        ]
    )
    return t, totals


def pbws_table(store: Store) -> tuple[TableData, dict[str, dict[str, int]]]:
    rows = store.query("SELECT x.session_id, x.comparison, x.category, x.choice FROM pbws x")
    counts = {
        comp: {cat: {"rm": 0, "coham": 0, "neither": 0} for cat in scales.PBWS_CATEGORIES}
        for comp in scales.COMPARISONS
    }
    for r in rows:
        cond = _chosen(_order(store, r["session_id"], r["comparison"]), r["choice"]) or "neither"
        if cond not in counts[r["comparison"]][r["category"]]:
            continue  # a comparison of other conditions than the paper's two: not in its table
        counts[r["comparison"]][r["category"]][cond] += 1
    t = TableData(
        "pbws",
        "Preference-Based Well-being Scores (count of subjects preferring)",
        ["category", "R1 C1", "R1 C2", "R1 neither", "R2 C1", "R2 C2", "R2 neither"],
        [],
    )
    keys = ("rm", "coham", "neither")
    for cat in scales.PBWS_CATEGORIES:
        t.rows.append([cat, *(str(counts[comp][cat][k]) for comp in scales.COMPARISONS for k in keys)])
    totals = {
        comp: {k: sum(counts[comp][cat][k] for cat in scales.PBWS_CATEGORIES) for k in keys}
        for comp in scales.COMPARISONS
    }
    t.footer.append(["total", *(str(totals[comp][k]) for comp in scales.COMPARISONS for k in keys)])
    return t, totals


def ams_table(store: Store) -> TableData:
    rows = store.query(
        "SELECT x.session_id, j.code subject, x.comparison, x.experienced, x.forward, x.backward, "
        'x."left" AS "left", x."right" AS "right" FROM ams x JOIN session s ON s.id = x.session_id '
        "JOIN subject j ON j.id = s.subject_id ORDER BY j.code, x.comparison"
    )
    t = TableData(
        "ams",
        "G-Alignment Mismatch Scores",
        ["subject", "evaluation", "body tilt experienced?", "forward", "backward", "left", "right"],
        [],
    )
    for r in rows:
        order = _order(store, r["session_id"], r["comparison"])
        if r["experienced"] == "both":
            exp = "C1 & C2"
        elif r["experienced"] == "none":
            exp = "-"
        else:
            exp = C.get(_chosen(order, r["experienced"]) or "", r["experienced"])
        bands = [("-" if r[d] == "none" else f"{r[d]} deg") for d in scales.AMS_DIRECTIONS]
        t.rows.append([r["subject"], r["comparison"], exp, *bands])
    return t


def preference_table(store: Store) -> tuple[TableData, dict[str, dict[str, int]]]:
    rows = store.query(
        "SELECT x.session_id, j.code subject, x.comparison, x.choice FROM preference x JOIN session s "
        "ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id ORDER BY j.code, x.comparison"
    )
    per: dict[str, dict[str, str]] = {}
    totals = {comp: {"rm": 0, "coham": 0, "none": 0} for comp in scales.COMPARISONS}
    for r in rows:
        cond = _chosen(_order(store, r["session_id"], r["comparison"]), r["choice"]) or "none"
        per.setdefault(r["subject"], {})[r["comparison"]] = C.get(cond, "no preference")
        totals[r["comparison"]][cond] += 1
    t = TableData(
        "preference",
        "Overall preference",
        ["subject", "R1", "R2"],
        [[s, v.get("R1", ""), v.get("R2", "")] for s, v in per.items()],
    )
    return t, totals


def compute_tables(store: Store) -> tuple[list[TableData], dict[str, Any]]:
    """All tables and the totals (the JSON of ``coham experiment tables --json``)."""
    misc, misc_totals = misc_tables(store)
    aws, aws_totals = _rated_table(
        "aws",
        "Accumulated Well-being Scores (AWS)",
        _scored(store, "aws", "metric", scales.AWS_METRICS),
        scales.AWS_METRICS,
        "metric",
    )
    pbws, pbws_totals = pbws_table(store)
    alac, alac_totals = _rated_table(
        "alac",
        "Accumulated G-ALignment Coherency Scores (ALAC)",
        _scored(store, "alac", None, ("alac",)),
        ("alac",),
        "",
    )
    pref, pref_totals = preference_table(store)
    tables = [*misc, aws, pbws, alac, ams_table(store), pref]
    totals = {
        "misc": misc_totals,
        "aws": aws_totals,
        "pbws": pbws_totals,
        "alac": alac_totals,
        "preference": pref_totals,
    }
    return tables, totals


# -- renderers ----------------------------------------------------------------------------


def to_rich(t: TableData):
    from rich.markup import escape
    from rich.table import Table

    table = Table(title=escape(t.title), title_justify="left")
    for i, c in enumerate(t.columns):
        table.add_column(escape(c), justify="left" if i < 2 else "right")
    for r in t.rows:
        table.add_row(*map(escape, r))
    if t.footer:
        table.add_section()
        for r in t.footer:
            table.add_row(*map(escape, r), style="bold")
    return table


def to_markdown(t: TableData) -> str:
    esc = lambda s: s.replace("|", "\\|")  # noqa: E731
    lines = [
        f"**{t.title}**",
        "",
        "| " + " | ".join(map(esc, t.columns)) + " |",
        "|" + "|".join("---" for _ in t.columns) + "|",
    ]
    lines += ["| " + " | ".join(map(esc, r)) + " |" for r in t.rows]
    lines += ["| " + " | ".join(f"**{esc(c)}**" if c else "" for c in r) + " |" for r in t.footer]
    return "\n".join(lines) + "\n"


def to_csv(t: TableData) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["table", *t.columns])
    for r in [*t.rows, *t.footer]:
        w.writerow([t.name, *r])
    return buf.getvalue()


_LATEX_SPECIAL = {
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "\\": r"\textbackslash{}",
    "*": r"$\star$",
    ">": r"$>$",
}


def _tex(s: str) -> str:
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in s).replace(" deg", r"$^\circ$")


def to_latex(t: TableData) -> str:
    spec = "ll" + "c" * (len(t.columns) - 2)
    out = [
        r"\begin{table}[ht]",
        r"\centering",
        rf"\caption{{{_tex(t.title)}}}",
        rf"\label{{tab:{t.name}}}",
        r"\small",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule",
        " & ".join(_tex(c) for c in t.columns) + r" \\",
        r"\midrule",
    ]
    out += [" & ".join(_tex(c) for c in r) + r" \\" for r in t.rows]
    if t.footer:
        out.append(r"\midrule")
        out += [" & ".join(_tex(c) for c in r) + r" \\" for r in t.footer]
    out += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(out)


RENDERERS = {"markdown": to_markdown, "csv": to_csv, "latex": to_latex}
