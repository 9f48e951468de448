"""CSV import and export of experiment data: one file per kind, named by its kind
(``rounds.csv``, ``misc.csv``, ``aws.csv``, ``pbws.csv``, ``alac.csv``, ``ams.csv``,
``preference.csv``, ``comments.csv``, and ``tilt_trials.csv``: the tilt-detection trials of
:mod:`coham.experiment.tilt`). Exports are written to temporary files and renamed into
place, from one snapshot of the database.

An import is one transaction: any error leaves the database as it was, and names the file,
the line (the header is line 1) and the column. Its rules:

- Files are UTF-8 (a byte-order mark is skipped), with LF or CRLF line ends, separated by
  ``,``, ``;`` or tabs (whichever splits the header into known columns). Quoting is strict: a
  quote that is never closed is refused where it opens, and every row must have as many fields
  as the header (Python's ``csv`` module would silently swallow rows into one field instead).
- A key (``KEYS``: the fields that identify a row, e.g. subject, day, round, point for MISC)
  appears once in an import; a second time is refused naming both lines.
- A key already in the database is refused unless ``replace`` is given; then each replaced row
  is reported. A round identical to the one stored is kept as it is (rounds are the schedule,
  usually written by ``coham experiment schedule --db`` before the ratings come).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from coham.errors import InputError
from coham.experiment import scales
from coham.experiment.errors import ExperimentError
from coham.experiment.schema import FILES, TABLES, Label, Real, Signs
from coham.experiment.storage import Store
from coham.io import write_text

#: Columns of each kind, in the order of an export; an import requires them all except those
#: in ``OPTIONAL`` and refuses others. The fields that identify a row of each kind (``KEYS``);
#: the rest are its values. All three read from the declaration (``schema.FILES``).
KINDS: dict[str, tuple[str, ...]] = {k: f.headers for k, f in FILES.items()}
OPTIONAL: dict[str, tuple[str, ...]] = {k: f.optional for k, f in FILES.items() if f.optional}
KEYS: dict[str, tuple[str, ...]] = {k: f.headers[: f.keys] for k, f in FILES.items()}
#: Import order: rounds before the ratings that refer to them.
ORDER = tuple(KINDS)
#: Field separators an import recognises.
DELIMITERS = (",", ";", "\t")


@dataclass
class Row:
    """One data row of an import file, with where it came from (for messages)."""

    path: Path
    line: int
    header: tuple[str, ...]
    values: dict[str, str]

    def where(self, column: str | None = None) -> str:
        """``FILE: line N, column I (NAME)``; the column is left out when there is none."""
        if column in self.header:
            return f"{self.path}: line {self.line}, column {self.header.index(column) + 1} ({column})"
        return f"{self.path}: line {self.line}"


@dataclass
class ImportResult:
    """What an import did: rows per kind (imported or replaced), the rows it replaced (one
    line each, ``--replace`` only) and the rows it found already stored as they are."""

    counts: dict[str, int] = field(default_factory=dict)
    replaced: list[str] = field(default_factory=list)
    unchanged: dict[str, int] = field(default_factory=dict)


# -- reading CSV --------------------------------------------------------------------------


def _decode(path: Path) -> str:
    """The file's text: UTF-8, a byte-order mark skipped. Other encodings are refused where
    the first foreign byte is (a wrong guess would corrupt names and comments)."""
    raw = path.read_bytes()
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputError(f"{path}: line 1, byte 1: UTF-16 text; save the file as UTF-8 (CSV UTF-8)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw.count(b"\n", 0, e.start) + 1
        col = e.start - (raw.rfind(b"\n", 0, e.start) + 1) + 1
        raise InputError(
            f"{path}: line {line}, byte {col}: not UTF-8 (byte 0x{raw[e.start]:02x}); save the file as UTF-8"
        ) from None
    if "\x00" in text:
        at = text.index("\x00")
        line = text.count("\n", 0, at) + 1
        raise InputError(f"{path}: line {line}: a NUL character; not a text file")
    return text


def _sniff(text: str, kind: str) -> str:
    """The separator that splits the header line into the most known column names (``,`` on
    a tie): spreadsheets in many locales write ``;``, and some write tabs."""
    first = text.split("\n", 1)[0].rstrip("\r")

    def known(d: str) -> int:
        return sum(c.strip().strip('"').strip().lower() in KINDS[kind] for c in first.split(d))

    return max(DELIMITERS, key=lambda d: (known(d), d == ","))


def _parse(text: str, delim: str, path: Path) -> list[tuple[int, list[str]]]:
    """Records of ``text`` as ``(line, fields)``, quoting as RFC 4180 (``"a ""b"" c"``, line
    breaks inside quotes); blank rows are skipped. Strict where ``csv`` is lenient: text after
    a closing quote, and a quote never closed, are refused with line and character."""
    records: list[tuple[int, list[str]]] = []
    fields: list[str] = []
    buf: list[str] = []
    state = "start"  # start of a field, "plain", "quoted", "closed" (after the closing quote)
    line, col, rec_line, opened = 1, 1, 1, (1, 1)
    i, n = 0, len(text)

    def end_record() -> None:
        fields.append("".join(buf))
        if any(f.strip() for f in fields):
            records.append((rec_line, list(fields)))
        fields.clear()
        buf.clear()

    while i < n:
        ch = text[i]
        if state == "quoted":
            if ch == '"' and text.startswith('""', i):
                buf.append('"')
                i, col = i + 2, col + 2
                continue
            if ch == '"':
                state = "closed"
            else:
                buf.append(ch)
            if ch == "\n" or (ch == "\r" and not text.startswith("\r\n", i)):
                line, col = line + 1, 1
            else:
                col += 1
            i += 1
            continue
        if ch in "\r\n":
            end_record()
            i += 2 if text.startswith("\r\n", i) else 1
            line, col, rec_line, state = line + 1, 1, line + 1, "start"
            continue
        if ch == delim:
            fields.append("".join(buf))
            buf.clear()
            state = "start"
        elif state == "closed":
            raise InputError(
                f"{path}: line {line}, character {col}: expected {delim!r} or the end of the line "
                f'after a closing quote, got {ch!r} (double a quote inside a quoted value: "")'
            )
        elif state == "start" and ch == '"':
            state, opened = "quoted", (line, col)
        else:
            buf.append(ch)
            state = "plain"
        i, col = i + 1, col + 1
    if state == "quoted":
        raise InputError(
            f"{path}: line {opened[0]}, character {opened[1]}: this quote is never closed (the value "
            "would run to the end of the file and swallow the rows after it)"
        )
    if fields or buf or state == "closed":
        end_record()
    return records


def read_rows(path: Path, kind: str) -> list[Row]:
    """The data rows of a ``kind`` file, checked: header columns known and complete, every
    row as many fields as the header, values stripped of outer spaces."""
    text = _decode(path)
    records = _parse(text, _sniff(text, kind), path)
    if not records:
        raise InputError(f"{path}: line 1: empty file; expected a header: {','.join(KINDS[kind])}")
    hline, names = records[0]
    header = tuple(c.strip().lower() for c in names)
    for i, c in enumerate(header):
        if c not in KINDS[kind]:
            raise InputError(
                f"{path}: line {hline}, column {i + 1}: unknown column {c!r}; "
                f"expected {', '.join(KINDS[kind])}"
            )
        if c in header[:i]:
            raise InputError(
                f"{path}: line {hline}, column {i + 1}: column {c!r} again "
                f"(first in column {header.index(c) + 1})"
            )
    missing = [c for c in KINDS[kind] if c not in header and c not in OPTIONAL.get(kind, ())]
    if missing:
        raise InputError(
            f"{path}: line {hline}: missing column(s) {', '.join(missing)}; expected {', '.join(KINDS[kind])}"
        )
    rows = []
    for line, fields in records[1:]:
        if len(fields) != len(header):
            raise InputError(
                f"{path}: line {line}, column {min(len(fields), len(header)) + 1}: {len(fields)} fields, "
                f"but the header has {len(header)} (quote a value that holds the separator)"
            )
        values = {c: v.strip() for c, v in zip(header, fields, strict=True)}
        rows.append(Row(path, line, header, values))
    return rows


# -- keys and what is stored ------------------------------------------------------------


def _key(kind: str, row: Row) -> tuple:
    """The row's key as stored: subject and day normalised, the round a number."""
    out = []
    for col in FILES[kind].columns[: FILES[kind].keys]:
        c = col.csv
        v = row.values.get(c, "")
        try:
            if isinstance(col.domain, Label):
                v = col.check(v)
        except ExperimentError as e:
            raise InputError(f"{row.where(c)}: {e}") from None
        if c in ("round", "trial") and v.isdigit():
            v = int(v)
        if c == "simulator":
            v = v or "centrifuge"
        out.append(v)
    return tuple(out)


def _label(kind: str, key: tuple) -> str:
    """A key for people: ``misc S1/N2 round 1 A``."""
    rest = [
        f"{c} {v}" if c in ("round", "trial") else str(v)
        for c, v in zip(KEYS[kind][2:], key[2:], strict=True)
    ]
    text = " ".join(v for v in rest if v and v != "centrifuge")
    return f"{kind} {key[0]}/{key[1]}" + (f" {text[:40]}" if text else "")


_J = "JOIN session s ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id"
#: What is stored under a key: the kind's values, selected by its key columns.
_STORED: dict[str, str] = {
    "rounds": "SELECT x.condition, COALESCE(x.comparison, '') comparison, x.flown, "
    f"COALESCE(x.run_path, '') run FROM round x {_J} WHERE j.code = ? AND s.day = ? AND "
    "s.simulator = ? AND x.number = ?",
    "misc": "SELECT m.score FROM misc m JOIN round x ON x.id = m.round_id "
    f"{_J} WHERE j.code = ? AND s.day = ? AND s.simulator = 'centrifuge' AND x.number = ? AND m.point = ?",
    "aws": f"SELECT x.score FROM aws x {_J} WHERE j.code = ? AND s.day = ? AND x.comparison = ? "
    "AND x.condition = ? AND x.metric = ?",
    "pbws": f"SELECT x.choice FROM pbws x {_J} WHERE j.code = ? AND s.day = ? AND x.comparison = ? "
    "AND x.category = ?",
    "alac": f"SELECT x.score FROM alac x {_J} WHERE j.code = ? AND s.day = ? AND x.comparison = ? "
    "AND x.condition = ?",
    "ams": f'SELECT x.experienced, x.forward, x.backward, x."left" AS "left", x."right" AS "right" '
    f"FROM ams x {_J} WHERE j.code = ? AND s.day = ? AND x.comparison = ?",
    "preference": f"SELECT x.choice FROM preference x {_J} WHERE j.code = ? AND s.day = ? "
    "AND x.comparison = ?",
    "comments": f"SELECT x.text FROM comment x {_J} WHERE j.code = ? AND s.day = ? "
    "AND COALESCE(x.comparison, '') = ? AND x.text = ?",
    "tilt_trials": "SELECT x.condition, x.axis, x.g_level_g, x.direction, x.tilt_rate_deg_s, "
    "x.max_tilt_deg, x.response_time_s, x.detected, x.reported_direction FROM tilt_trial x "
    "JOIN subject j ON j.id = x.subject_id WHERE j.code = ? AND x.session = ? AND x.trial = ?",
}


def _stored(store: Store, kind: str, key: tuple) -> dict[str, object] | None:
    rows = store.query(_STORED[kind], key)
    return rows[0] if rows else None


def _same_round(stored: dict[str, object], row: Row) -> bool:
    """Whether a rounds row says what is stored (an empty ``run`` keeps the stored one)."""
    v = row.values
    try:
        flown = int(_flag(v.get("flown") or "1", "flown"))
    except ExperimentError:
        return False
    return (v.get("condition"), v.get("comparison") or "", flown) == (
        stored["condition"],
        stored["comparison"],
        stored["flown"],
    ) and v.get("run", "") in ("", stored["run"])


def _values(kind: str, values: dict[str, object]) -> str:
    return ", ".join(f"{c} {values[c]}" for c in KINDS[kind] if c not in KEYS[kind] and c in values)


# -- applying rows ------------------------------------------------------------------------


def _flag(value: str, field: str) -> bool:
    v = value.strip().lower()
    if v in ("1", "true", "yes", "y"):
        return True
    if v in ("0", "false", "no", "n"):
        return False
    raise ExperimentError(f"{field}: expected 1/0 (or true/false), got {value!r}", field)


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
        if g("run"):
            # Restores what was attached when the export was made; the file may have moved.
            store.attach_run(g("subject"), g("day"), g("round"), g("run"), check=False)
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
            **{d: g(d) for d in scales.AMS_DIRECTIONS},
        )
    elif kind == "preference":
        store.record_preference(g("subject"), g("day"), g("comparison"), g("choice"))
    elif kind == "comments":
        store.add_comment(g("subject"), g("day"), g("text"), g("comparison") or None)
    elif kind == "tilt_trials":
        store.record_tilt_trial(
            g("subject"),
            g("session"),
            g("trial"),
            **{c: g(c) for c in KINDS[kind][3:]},
        )


def _column_of(kind: str, err: ExperimentError) -> str | None:
    """The CSV column an error's field is read from (``misc score`` -> ``score``)."""
    return FILES[kind].header_of(err.field)


def kind_of(path: Path) -> str:
    kind = path.stem
    if kind not in KINDS:
        raise InputError(f"{path}: unknown kind {kind!r}; name the file after one of: {', '.join(KINDS)}")
    return kind


def _files(paths: Iterable[str | Path]) -> list[Path]:
    """The files to import, in ``ORDER`` (a folder gives every known kind in it)."""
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
    return sorted(files, key=lambda f: ORDER.index(kind_of(f)))


def _unique(kind: str, rows: list[Row], seen: dict[tuple, Row]) -> list[tuple[tuple, Row]]:
    """Each row with its key; a key seen before in this import is refused naming both lines
    (silently letting the last row win would hide a typing error in one of them)."""
    out = []
    for row in rows:
        key = (kind, _key(kind, row))
        if key in seen:
            first = seen[key]
            at = f"line {first.line}" if first.path == row.path else f"{first.path}: line {first.line}"
            raise InputError(
                f"{row.where(KEYS[kind][-1])}: {_label(kind, key[1])} again (first at {at}); "
                "each key may appear once in an import"
            )
        seen[key] = row
        out.append((key[1], row))
    return out


def import_files(
    store: Store,
    paths: Iterable[str | Path],
    replace: bool = False,
    log: Callable[[str], None] | None = None,
) -> ImportResult:
    """Import CSV files (a folder means every known kind in it) in one transaction.

    On any error nothing is imported, and the error names the file, the line (counting the
    header as line 1) and the column. A key stored already is refused unless ``replace``; each
    replaced row is then described in the result (and passed to ``log``).
    """
    files = _files(paths)
    seen: dict[tuple, Row] = {}
    parsed = [(kind_of(f), _unique(kind_of(f), read_rows(f, kind_of(f)), seen)) for f in files]
    result = ImportResult()
    with store.transaction():
        plan: list[tuple[str, tuple, Row, dict | None]] = []
        clashes: list[tuple[str, tuple, Row]] = []
        for kind, rows in parsed:
            for key, row in rows:
                old = _stored(store, kind, key)
                if old is not None and (kind == "comments" or (kind == "rounds" and _same_round(old, row))):
                    result.unchanged[kind] = result.unchanged.get(kind, 0) + 1
                    if kind == "comments" and not replace:
                        clashes.append((kind, key, row))
                    continue
                if old is not None and not replace:
                    clashes.append((kind, key, row))
                plan.append((kind, key, row, old))
        if clashes:
            kind, key, row = clashes[0]
            more = f" (and {len(clashes) - 1} more row(s))" if len(clashes) > 1 else ""
            raise InputError(
                f"{row.where(KEYS[kind][-1])}: {_label(kind, key)} is already in the database{more}; "
                "nothing was imported (pass --replace to overwrite what is stored)"
            )
        for kind, key, row, old in plan:
            try:
                _apply(store, kind, row.values)
            except ExperimentError as e:
                raise InputError(f"{row.where(_column_of(kind, e))}: {e}") from None
            result.counts[kind] = result.counts.get(kind, 0) + 1
            if old is not None:
                note = f"replaced {_label(kind, key)}: {_values(kind, old)} -> {_values(kind, row.values)}"
                result.replaced.append(note)
                if log is not None:
                    log(note)
    return result


# -- export -------------------------------------------------------------------------------


def export_rows(store: Store) -> dict[str, list[dict[str, object]]]:
    """Every kind's rows, in the import format, from one snapshot of the database."""
    q = store.query
    base = "FROM {t} x JOIN session s ON s.id = x.session_id JOIN subject j ON j.id = s.subject_id"
    with store.snapshot():
        return {
            "rounds": q(
                "SELECT j.code subject, s.day, s.simulator, r.number round, r.condition, "
                "COALESCE(r.comparison, '') comparison, r.flown, COALESCE(r.run_path, '') run "
                "FROM round r JOIN session s ON s.id = r.session_id JOIN subject j ON "
                "j.id = s.subject_id ORDER BY j.code, s.day, s.simulator, r.number"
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
            "tilt_trials": [
                _tilt_row(r)
                for r in q(
                    "SELECT j.code subject, x.session, x.trial, x.condition, x.axis, x.g_level_g, "
                    "x.direction, x.tilt_rate_deg_s, x.max_tilt_deg, x.response_time_s, x.detected, "
                    "x.reported_direction FROM tilt_trial x JOIN subject j ON j.id = x.subject_id "
                    "ORDER BY j.code, x.session, x.trial"
                )
            ],
        }


def _tilt_row(row: dict[str, object]) -> dict[str, object]:
    """A stored tilt trial in the import format: signs written ``+1``/``-1``, no response time
    empty, numbers as Python writes them (shortest text that reads back the same)."""
    out = dict(row)
    for col in TABLES["tilt_trial"]:
        v = out.get(col.name)
        if isinstance(col.domain, Signs):
            out[col.name] = f"{v:+d}" if v else "0"
        elif isinstance(col.domain, Real):
            out[col.name] = "" if v is None else repr(float(v))
    return out


def to_csv(kind: str, rows: list[dict[str, object]]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=KINDS[kind], lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def export_dir(store: Store, folder: str | Path) -> list[Path]:
    """Write every kind to ``folder/KIND.csv`` (each file atomically)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder}: is a file, expected a folder for the CSV files")
    return [write_text(to_csv(k, rows), folder / f"{k}.csv") for k, rows in export_rows(store).items()]
