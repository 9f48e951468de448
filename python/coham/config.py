"""Cueing configuration: frozen dataclasses **derived from the Rust core's schema** (one source of
truth: ``coham._core.config_schema()``), with the same field names as the core, the TOML files and
the C ABI. Defaults come from the core too: use :func:`default_config`.

TOML layout (every section and key optional; unknown keys are refused)::

    preset = "desdemona"        # base platform preset (see PLATFORMS)
    filter = "coham"            # a filter of coham.filters.REGISTRY: "rocketman" (or "rm"),
                                # "coham", "coham-smooth", "predictive"

    [platform]                  # PlatformConfig fields, e.g.
    tilt_rate_max_deg_s = 60.0

    [caz]                       # CAZ half-width [deg] against simulator G [G] (all filters)
    g_sim_g = [1.0, 3.0]
    half_width_deg = [5.0, 5.0]

    [coham]                     # COHAM's parameters (coham only)
    g_floor_g = 1.8

    [coham_smooth]              # coham-smooth, and predictive (which builds coham-smooth)
    [predictive]                # predictive only

    [g_scale]                   # Calc Gact table: aircraft Nz [G] -> simulator G [G]
    nz_g = [1.0, 9.0]
    g_sim_g = [1.4, 3.0]

    [stick_law]                 # pitch stick [lbf] -> incremental Nz [G]
    stick_pitch_lbf = [-17.0, -1.0, 2.0, 32.0]
    nz_incremental_g = [-4.0, 0.0, 0.0, 8.0]

    [input_limits]
    fault_hold_s = 0.5

    [columns]                   # not cueing: which header of the log holds each input column
    nz_g = "Nz pilot"           # (read by :func:`columns_of`; CLI --map overrides it)

Every field with its unit and meaning: :func:`schema_table` (and docs/guide.md's configuration
section, generated from it).
"""

from __future__ import annotations

import dataclasses
import functools
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from coham import _core
from coham.columns import check_names
from coham.errors import ConfigError, did_you_mean
from coham.filters import NAMES, canonical

PLATFORMS: tuple[str, ...] = tuple(_core.PLATFORMS)
#: The filters' names, in id order (the registry's: :mod:`coham.filters`).
FILTERS: tuple[str, ...] = NAMES
#: The core's schema: one dict per field (``section``, ``name``, ``kind``, ``unit``, ``doc``...).
SCHEMA: tuple[dict[str, Any], ...] = tuple(_core.config_schema())

_CLASS_NAMES = {"g_scale": "GScaleTable", "stick_law": "StickLawTable", "input_limits": "InputLimits"}


def _class_name(section: str, is_table: bool) -> str:
    if section in _CLASS_NAMES:
        return _CLASS_NAMES[section]
    return "".join(w.capitalize() for w in section.split("_")) + ("Table" if is_table else "Config")


def _section_classes() -> dict[str, type]:
    """One frozen dataclass per schema section, fields in schema order, documented from it."""
    sections: dict[str, list[dict[str, Any]]] = {}
    for f in SCHEMA:
        if f["section"]:
            sections.setdefault(f["section"], []).append(f)
    out = {}
    for section, fields in sections.items():
        is_table = fields[0]["kind"] == "table"
        spec: list[tuple[str, type]] = []
        doc = []
        for f in fields:
            if f["kind"] == "table":
                spec += [(f["x_name"], tuple), (f["y_name"], tuple)]
                doc.append(f"{f['x_name']}, {f['y_name']} : tuple of float\n    {f['doc']}")
            elif f["kind"] == "choice":
                spec.append((f["name"], str))
                doc.append(f"{f['name']} : {{{', '.join(map(repr, f['options']))}}}\n    {f['doc']}")
            else:
                spec.append((f["name"], float))
                doc.append(f"{f['name']} : float\n    [{f['unit']}] {f['doc']}")
        cls = dataclasses.make_dataclass(_class_name(section, is_table), spec, frozen=True)
        cls.__module__ = __name__
        cls.__doc__ = (
            f"Section ``[{section}]`` (from the core's schema).\n\nParameters\n----------\n" + "\n".join(doc)
        )
        out[section] = cls
    return out


SECTIONS: dict[str, type] = _section_classes()
PlatformConfig = SECTIONS["platform"]
GScaleTable = SECTIONS["g_scale"]
StickLawTable = SECTIONS["stick_law"]
CazTable = SECTIONS["caz"]
CohamConfig = SECTIONS["coham"]
CohamSmoothConfig = SECTIONS["coham_smooth"]
PredictiveConfig = SECTIONS["predictive"]
InputLimits = SECTIONS["input_limits"]
#: Each section's field names, in order.
_SECTION_FIELDS: dict[str, tuple[str, ...]] = {
    name: tuple(f.name for f in dataclasses.fields(cls)) for name, cls in SECTIONS.items()
}


class _CueConfigMethods:
    """Methods of :class:`CueConfig` (its fields come from the schema)."""

    def core_dict(self) -> dict[str, Any]:
        """:meth:`to_dict`, built once per configuration and kept: what this package hands to
        the core on a run's path (a configuration crosses into Rust as this one dict). Read
        only: change a copy (:meth:`to_dict` gives a fresh one)."""
        d = self.__dict__.get("_core_dict")
        if d is None:
            d = self.to_dict()
            object.__setattr__(self, "_core_dict", d)  # frozen: the fields; this is a cache
        return d

    def to_dict(self) -> dict[str, Any]:
        """Nested dict with the core's field names (what ``coham._core`` and TOML accept)."""
        d: dict[str, Any] = {"filter": self.filter}
        for name, fields in _SECTION_FIELDS.items():
            # The sections hold only floats, strings and tuples of floats: no deep copy needed
            # (dataclasses.asdict's took ~0.25 ms per config, the most of a sweep's expansion).
            sec = getattr(self, name)
            values = ((k, getattr(sec, k)) for k in fields)
            d[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in values}
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CueConfig:
        """From a complete nested dict (as :meth:`to_dict` or ``_core.default_config`` give)."""
        sections = {}
        for name, sc in SECTIONS.items():
            values = {k: tuple(v) if isinstance(v, list) else v for k, v in d[name].items()}
            sections[name] = sc(**values)
        return cls(filter=d["filter"], **sections)

    def with_filter(self, filter: str) -> CueConfig:
        """The same configuration running another filter (a name or alias of
        :data:`coham.filters.REGISTRY`: ``"rm"`` means ``"rocketman"``)."""
        return dataclasses.replace(self, filter=canonical(filter))

    def replace(self, **sections: dict[str, Any]) -> CueConfig:
        """A copy with some fields changed, validated: ``cfg.replace(coham={"g_floor_g": 2.0})``."""
        return merge(self, sections)


#: Everything the cueing needs: ``filter`` (a name) and one attribute per section dataclass
#: (:data:`SECTIONS`), e.g. ``cfg.platform.tilt_acc_max_deg_s2`` or ``cfg.caz.half_width_deg``.
#: Build with :func:`default_config` or :func:`load_config`.
CueConfig = dataclasses.make_dataclass(
    "CueConfig",
    [("filter", str)] + [(name, cls) for name, cls in SECTIONS.items()],
    bases=(_CueConfigMethods,),
    frozen=True,
)
CueConfig.__module__ = __name__
CueConfig.__doc__ = """Everything the cueing needs. Build with :func:`default_config` or :func:`load_config`.

``filter`` names the filter; every other attribute is a section dataclass (:data:`SECTIONS`),
e.g. ``cfg.platform.tilt_acc_max_deg_s2`` or ``cfg.caz.half_width_deg``."""


def canonical_platform(name: Any, field: str = "platform") -> str:
    """The canonical (lower-case) name of platform preset ``name``, matched ignoring case
    (``"Desdemona"``, ``"NASTAR"``); :class:`ConfigError` naming ``field``, listing the presets
    and suggesting the closest otherwise."""
    if not isinstance(name, str):
        raise ConfigError(f"{field}: expected a preset name (a string), got {name!r}")
    key = name.strip().casefold()
    for p in PLATFORMS:
        if p.casefold() == key:
            return p
    raise ConfigError(
        f"{field}: expected one of {', '.join(PLATFORMS)}; got {name!r}{did_you_mean(name, PLATFORMS)}"
    )


def default_config(platform: str = "desdemona", filter: str = "coham") -> CueConfig:
    """The core's defaults for a platform preset and filter (both in any case: ``"NASTAR"``,
    ``"RM"``; normalised to the canonical names).

    Examples
    --------
    >>> cfg = default_config("desdemona")
    >>> cfg.caz.half_width_deg, cfg.coham.g_floor_g, cfg.platform.arm_radius_m
    ((5.0, 5.0), 1.8, 4.0)
    """
    return _defaults(canonical_platform(platform), canonical(filter))


@functools.cache
def _defaults(platform: str, filter: str) -> CueConfig:
    """The core's defaults, read from the core once per platform and filter (a CueConfig is
    frozen, so one object serves every caller)."""
    return CueConfig.from_dict(_core.default_config(platform, filter))


def validate(config: CueConfig | dict[str, Any], dt_s: float = 0.01) -> CueConfig:
    """Check a configuration with the core's own validation; raise :class:`ConfigError`."""
    d = config.to_dict() if isinstance(config, CueConfig) else config
    _check_tables(d)
    try:
        return CueConfig.from_dict(_core.validate_config(d, float(dt_s)))
    except (KeyError, TypeError, ValueError) as e:
        msg = e.args[0] if e.args else str(e)
        raise ConfigError(msg) from None


#: Each table section's (x list, y list) names.
_TABLES: dict[str, tuple[str, str]] = {
    f["section"]: (f["x_name"], f["y_name"]) for f in SCHEMA if f["kind"] == "table"
}
#: Every field of the schema by section (``""``: the top level), with what it expects.
_FIELDS: dict[str, dict[str, dict[str, Any]]] = {}
for _f in SCHEMA:
    if _f["kind"] == "table":
        for _n in (_f["x_name"], _f["y_name"]):
            _FIELDS.setdefault(_f["section"], {})[_n] = _f
    else:
        _FIELDS.setdefault(_f["section"], {})[_f["name"]] = _f


def _check_tables(d: Mapping[str, Any]) -> None:
    """A table whose two lists differ in length, named with both lists and their lengths (the
    core would only say the point count is wrong)."""
    for section, (x, y) in _TABLES.items():
        sec = d.get(section)
        if not isinstance(sec, Mapping):
            continue
        xs, ys = sec.get(x), sec.get(y)
        if isinstance(xs, (list, tuple)) and isinstance(ys, (list, tuple)) and len(xs) != len(ys):
            raise ConfigError(
                f"[{section}]: {x} and {y} differ in length ({x} has {len(xs)}, {y} has "
                f"{len(ys)}); expected one {y} value per {x} value"
            )


def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return f"a boolean ({value!r})"
    if isinstance(value, str):
        return f"a string ({value!r})"
    if isinstance(value, (int, float)):
        return f"a number ({value!r})"
    if isinstance(value, (list, tuple)):
        return f"a list ({list(value)!r})"
    if isinstance(value, Mapping):
        return "a table"
    return f"{type(value).__name__} ({value!r})"


def _check_field(section: str, name: str, value: Any, source: str) -> None:
    """Refuse an unknown field (with the closest names) or a value of the wrong type (naming
    the field and the type it takes) before the core sees it."""
    fields = _FIELDS.get(section, {})
    dotted = f"{section}.{name}" if section else name
    f = fields.get(name)
    if f is None:
        raise ConfigError(
            f"{source}: unknown field {dotted}{did_you_mean(name, fields)}; [{section}] has "
            f"{', '.join(fields)}"
        )
    if f["kind"] == "table":
        ok = isinstance(value, (list, tuple)) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
        )
        want = "a list of numbers"
    elif f["kind"] == "choice":
        ok = isinstance(value, str)
        want = f"one of {', '.join(f['options'])} (a string)"
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        want = f"a number [{f['unit']}]"
    if not ok:
        raise ConfigError(f"{source}: {dotted}: wrong type: expected {want}, got {_type_name(value)}")


def merge(base: CueConfig, overrides: dict[str, Any], source: str = "config") -> CueConfig:
    """``base`` with the sections of a nested dict (e.g. parsed TOML) laid over it, validated."""
    d = base.to_dict()
    _lay_over(d, overrides, source)
    try:
        return validate(d)
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None


def _lay_over(d: dict[str, Any], overrides: dict[str, Any], source: str) -> None:
    """Lay the sections of ``overrides`` over the nested dict ``d`` (in place), refusing an
    unknown section or one that is not a table, naming ``source``."""
    for section, values in overrides.items():
        if section == "filter":
            try:
                d["filter"] = canonical(values) if isinstance(values, str) else values
            except ConfigError as e:
                raise ConfigError(f"{source}: {e}") from None
            continue
        if section not in d:
            known = ", ".join(SECTIONS)
            hint = did_you_mean(section, [*SECTIONS, "filter", "preset"])
            raise ConfigError(f"{source}: unknown section [{section}]{hint} (expected one of: {known})")
        if not isinstance(values, dict):
            raise ConfigError(f"{source}: `{section}` must be a [table] of fields, got {values!r}")
        for name, value in values.items():
            _check_field(section, name, value, source)
        d[section] = {**d[section], **values}


def read_toml(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """A TOML file as a dict; :class:`ConfigError` naming the file and what is wrong: missing,
    unreadable (a directory, no permission), not UTF-8 text (a binary file), not valid TOML."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read it: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(
            f"{path}: not a TOML text file (byte {e.start} is {data[e.start : e.start + 1]!r}, not "
            "UTF-8 text: a binary file?); expected a TOML file"
        ) from None
    if "\x00" in text:
        raise ConfigError(
            f"{path}: not a TOML text file (it holds NUL bytes: a binary file?); expected a TOML file"
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None


def columns_of(path: str | Path) -> dict[str, str]:
    """The ``[columns]`` table of a TOML file (canonical input column -> the log's header), or
    ``{}``. Unknown column names are refused by name."""
    doc = read_toml(path)
    cols = doc.get("columns", {})
    if not isinstance(cols, dict) or not all(isinstance(v, str) for v in cols.values()):
        raise ConfigError(f'{path}: [columns] must map input columns to header names, e.g. nz_g = "Nz"')
    check_names(cols, f"{path}: [columns]", ConfigError)
    return dict(cols)


def run_config(
    path: str | Path | None = None,
    platform: str | None = None,
    filter: str | None = None,
    options: Mapping[str, Mapping[str, Any]] | None = None,
) -> tuple[CueConfig, str]:
    """The configuration a run uses and its platform preset's name, by coham's one precedence
    (each layer over the one before):

    1. the core's defaults of the platform preset (``platform``, else the file's ``preset``,
       else ``"desdemona"``) and the filter (``filter``, else the file's ``filter``, else
       ``"coham"``; ``"rm"`` means ``"rocketman"``);
    2. the TOML file's sections (``path``; ``[columns]`` is checked, and left to
       :func:`columns_of`);
    3. ``options``: sections set on the command line, under the name of the option that set
       them, which errors then name: ``{"--conditioning": {"conditioning": {"mode": "on"}}}``.

    So ``--platform`` and ``--filter`` choose over the file's ``preset`` and ``filter``, and
    the file's fields still apply over that preset's defaults. Errors name the file and the
    field (or the option). :func:`load_config` and the command lines read configurations
    through this function.
    """
    doc: dict[str, Any] = {}
    if path is not None:
        path = Path(path)
        doc = read_toml(path)
    preset = platform or doc.pop("preset", "desdemona")
    doc.pop("preset", None)
    flt = filter or doc.pop("filter", "coham")
    doc.pop("filter", None)
    try:
        # Any case ("Desdemona", "NASTAR"); the canonical name is what provenance records.
        preset = canonical_platform(preset)
        if not isinstance(flt, str):
            raise ConfigError(f"filter: expected a filter name (a string), got {flt!r}")
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}" if path is not None else str(e)) from None
    if "columns" in doc:
        columns_of(path)  # checked here too, so a bad [columns] fails whichever command reads it
        doc.pop("columns")
    try:
        base = default_config(preset, flt)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}" if path is not None else str(e)) from None
    layers = ([(str(path), doc)] if path is not None else []) + [
        (option, dict(sections)) for option, sections in (options or {}).items()
    ]
    if not layers:
        return base, str(preset)
    # Validated once: every layer laid over the defaults, then the core's check. Only when
    # that refuses are the layers validated one by one, so that the error names the layer.
    d = base.to_dict()
    try:
        for source, sections in layers:
            _lay_over(d, sections, source)
        return validate(d), str(preset)
    except ConfigError:
        cfg = base
        for source, sections in layers:
            cfg = merge(cfg, sections, source)
        return cfg, str(preset)


def load_config(path: str | Path, platform: str | None = None, filter: str | None = None) -> CueConfig:
    """Read a TOML configuration over the defaults of its ``preset`` (or ``platform``).

    ``platform`` and ``filter`` given here override ``preset`` and ``filter`` in the file
    (:func:`run_config` states the precedence). ``[columns]`` is not cueing configuration and
    is left to :func:`columns_of` (checked there). Errors name the file and the field.
    """
    return run_config(path, platform, filter)[0]


def schema_table() -> list[tuple[str, str, str, str]]:
    """``(dotted field, unit, accepted range, meaning)`` for every field, in TOML order (for docs
    and help; the ranges are the core's, as its error messages state them)."""
    rows = []
    for f in SCHEMA:
        if f["kind"] == "table":
            rows.append((f"{f['section']}.{f['x_name']}, .{f['y_name']}", "", f.get("range") or "", f["doc"]))
        elif f["kind"] == "choice":
            name = f"{f['section']}.{f['name']}" if f["section"] else f["name"]
            rows.append((name, "", f"one of: {', '.join(f['options'])}", f["doc"]))
        else:
            rows.append((f"{f['section']}.{f['name']}", f["unit"], f.get("range") or "", f["doc"]))
    return rows


def config_reference() -> str:
    """``docs/configuration.md``: every field with its unit, accepted range, default (Desdemona,
    COHAM) and meaning, generated from the core's schema (``tools/gen_config_doc.py``; a test
    keeps the committed file current)."""
    defaults = default_config("desdemona", "coham").to_dict()
    dt_range = next(r["text"] for r in _core.config_ranges() if r["field"] == "dt_s")

    def default(dotted: str) -> str:
        section, _, name = dotted.partition(".")
        if not name:
            return str(defaults.get(section, ""))
        if "," in name:  # a table: both lists
            sec = defaults.get(section, {})
            return "; ".join(f"{k} = {v}" for k, v in sec.items())
        v = defaults.get(section, {}).get(name, "")
        return f"{v:g}" if isinstance(v, float) else str(v)

    lines = [
        "# Configuration reference",
        "",
        "Generated from the core's schema by `tools/gen_config_doc.py` (do not edit by hand; a test",
        "checks it is current). Every field can be set in a TOML file (`[section]` then `name = value`),",
        "from Python (`coham.default_config(...).replace(section={...})`) and from C",
        '(`coham_config_set(cfg, "section.name", value)`). A value outside its accepted range is refused',
        "with the field named and the range stated. Defaults are those of the `desdemona` preset",
        f"running `coham`; the sample time `dt_s` must lie in {dt_range}.",
        "",
        "Each range is declared once, as data, on its field's line in its section's `section!`",
        "(`crates/coham-core/src/ranges.rs` explains the notation: bounds, open or closed, what `inf`",
        "means, whole numbers, relations to other fields); validation, the error",
        "text, `coham._core.config_schema()` and this table read it. `crates/coham-core/tests/ranges.rs`",
        "tests every bound on both sides (the value at it accepted with every output column of every",
        "filter finite, its neighbour one ulp outside refused naming the field) and edge values",
        "(1e-300, subnormals, the largest double, inf); `make fuzz` draws them through the C ABI.",
        "",
        "| field | unit | accepted | default | meaning |",
        "|---|---|---|---|---|",
    ]
    for name, unit, rng, doc in schema_table():
        cells = [f"`{name}`", unit, rng, default(name), doc]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"
