"""A sweep's specification (TOML) and the runs it expands to.

```toml
[sweep]
inputs = ["logs/a.csv"]                              # recorded logs, and/or
scenarios = [{ name = "canyon", seeds = [1, 2] }]   # flights flown once per (scenario, seed)
filters = ["coham"]
platform = "desdemona"
perception = false                                   # true: perception measures in every row
[grid]                                               # any config field by its dotted name
"coham.caz_deg" = [3.0, 4.0, 5.0]                    # (CAZ: the [caz] table's half-widths,
"coham.lp2_natural_freq_rad_s" = [0.5, 1.0, 2.0]     #  written "caz.half_width_deg")
[random]                                             # optional: n samples from ranges
n = 20
seed = 1
"coham_smooth.acc_reserve_norm" = [0.0, 0.5]
```

Every run is one (input, filter, configuration); its ``run_id`` is a hash of the input's
content, the filter and the full resolved configuration, so the same run always has the same id
(``--resume`` skips ids already in the results) and a changed input or default is a new run.
Grid points and random samples combine: each random sample is crossed with the grid.

**A field is crossed only with the filters that read it** (:func:`coham.filters.reads`, from
the registry's ``sections``): a field of a section some filter lists as its own (``[coham]``:
coham; ``[coham_smooth]``: coham-smooth and predictive; ``[predictive]``: predictive) varies
only the runs of the filters that list it, so a sweep of ``coham_smooth.*`` does not multiply
Rocket Man's or COHAM's runs; every other section (``[platform]``, ``[caz]``, ``[g_scale]``,
``[stick_law]``, ``[input_limits]``, ``[conditioning]``) is crossed with every filter. In a
filter's row a swept field it does not read is NaN (its ``config`` holds the default). A field
none of the sweep's filters reads is refused. An
``[optuna]`` section (``trials``, ``objectives``, ``seed``, ``parallel`` and field ranges)
searches instead (multi-objective TPE), on the same cluster.
``caz.half_width_deg`` sets a constant CAZ (every point of the ``[caz]`` table).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from coham.config import PLATFORMS, SCHEMA, CueConfig, default_config, validate
from coham.errors import ConfigError
from coham.filters import ACCEPTED, known, readers, reads

SWEEP_FIELDS = ("inputs", "scenarios", "filters", "platform", "perception")
#: Each table section's x list (not sweepable as one number).
TABLE_X = {f["section"]: f["x_name"] for f in SCHEMA if f["kind"] == "table"}
#: Every field a sweep may name, dotted (numbers, and tables by their lists).
FIELDS = frozenset(
    name
    for f in SCHEMA
    if f["section"]
    for name in (
        (f"{f['section']}.{f['x_name']}", f"{f['section']}.{f['y_name']}")
        if f["kind"] == "table"
        else (f"{f['section']}.{f['name']}",)
    )
)


@dataclass(frozen=True)
class Run:
    """One run of a sweep."""

    run_id: str
    input: str  # a log's path, or "scenario:NAME:SEED"
    filter: str
    platform: str
    params: dict[str, float]  # the swept fields its filter reads, by dotted name
    config: dict[str, Any] = field(repr=False)  # the full resolved config (CueConfig.to_dict())
    perception: bool = False  # add the perception measures to its row
    not_read: tuple[str, ...] = ()  # the sweep's other fields (its filter does not read them): NaN in its row


@dataclass(frozen=True)
class Spec:
    """A parsed, validated sweep specification."""

    inputs: tuple[str, ...]
    scenarios: tuple[tuple[str, int], ...]
    filters: tuple[str, ...]
    platform: str
    grid: dict[str, tuple[float, ...]]
    random_n: int
    random_seed: int
    random_ranges: dict[str, tuple[float, float]]
    source: str
    #: Adaptive search instead of a grid ([optuna]): trials per filter, the measures to
    #: minimise (means over the inputs), the seed, trials in flight, and the ranges.
    optuna_trials: int = 0
    optuna_objectives: tuple[str, ...] = ()
    optuna_seed: int = 0
    optuna_parallel: int = 0
    optuna_ranges: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: Add the perception measures (canal, observer, SVC: ``coham.perception.METRIC_KEYS``)
    #: to every row.
    perception: bool = False


#: The most runs one sweep expands to: the driver holds every run (its id, its point and its
#: resolved config, about 4.9 KB each, measured) and validates every point (about 1.4 ms each)
#: before anything flies, so 250 000 runs are about 1.2 GB and 6 min of checks. A larger sweep
#: is refused, with its size, before any point is built.
MAX_RUNS = 250_000


def _points_of(filter: str, grid: dict[str, tuple[float, ...]], n: int, random: tuple[str, ...]) -> int:
    """How many points a filter runs: the grid and the random samples of the fields it reads."""
    g = math.prod(len(v) for k, v in grid.items() if reads(filter, k))
    return g * (max(n, 1) if any(reads(filter, k) for k in random) else 1)


def _size_check(
    source: str,
    grid: dict[str, tuple[float, ...]],
    n: int,
    filters: list[str],
    inputs: int,
    random: tuple[str, ...] = (),
) -> None:
    """Refuse a sweep larger than :data:`MAX_RUNS`, saying how large it is and why (each filter
    crossed with the fields it reads)."""
    per_filter = {f: _points_of(f, grid, n, random) for f in filters}
    runs = sum(per_filter.values()) * inputs
    if runs > MAX_RUNS:
        parts = [" x ".join(str(len(v)) for v in grid.values()) + " grid points"] if grid else []
        if n:
            parts.append(f"{n:,} random samples")
        parts.append(f"{len(filters)} filter(s)")
        full = math.prod(len(v) for v in grid.values()) * max(n, 1)
        fewer = [f"{f} {p:,}" for f, p in per_filter.items() if p != full]
        if fewer:
            parts[-1] += f" (points of the fields each reads: {', '.join(fewer)})"
        parts.append(f"{inputs} input(s)")
        raise ConfigError(
            f"{source}: the sweep has {runs:,} runs ({', '.join(parts)}); this driver holds at most "
            f"{MAX_RUNS:,} (about 4.9 KB each): split it into several sweeps, or sample the space "
            "with [random] n"
        )


def _numbers(values: Any, where: str) -> tuple[float, ...]:
    if isinstance(values, dict):  # TOML read `coham.x = [...]` as a table: the name needs quotes
        raise ConfigError(f'{where}: write dotted field names in quotes: "section.field" = [...]')
    if not isinstance(values, list) or not values:
        raise ConfigError(f"{where}: expected a non-empty list of numbers")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v):
            raise ConfigError(f"{where}: expected finite numbers, got {v!r}")
        out.append(float(v))
    return tuple(out)


def _count(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ConfigError(f"{where}: expected a non-negative integer, got {v!r}")
    return v


def _range(v: Any, where: str, strict: bool) -> tuple[float, float]:
    """``[low, high]``: two numbers, low below (``strict``) or at most high."""
    vals = _numbers(v, where)
    if len(vals) != 2 or not (vals[0] < vals[1] if strict else vals[0] <= vals[1]):
        op = "<" if strict else "<="
        raise ConfigError(f"{where}: expected [low, high] with low {op} high, got {list(vals)}")
    return vals[0], vals[1]


def parse(doc: dict[str, Any], source: str, base: Path) -> Spec:
    """Validate a parsed TOML document; log paths are relative to ``base``."""
    unknown = set(doc) - {"sweep", "grid", "random", "optuna"}
    if unknown:
        raise ConfigError(
            f"{source}: unknown section(s) {sorted(unknown)}; expected [sweep], [grid], [random], [optuna]"
        )
    sw = doc.get("sweep")
    if not isinstance(sw, dict):
        raise ConfigError(f"{source}: missing [sweep]")
    bad = set(sw) - set(SWEEP_FIELDS)
    if bad:
        raise ConfigError(
            f"{source}: [sweep]: unknown field(s) {sorted(bad)}; expected {', '.join(SWEEP_FIELDS)}"
        )
    inputs = sw.get("inputs", [])
    if not isinstance(inputs, list) or not all(isinstance(i, str) for i in inputs):
        raise ConfigError(f"{source}: sweep.inputs: expected a list of file paths")
    resolved = []
    for i in inputs:
        p = (base / i) if not Path(i).is_absolute() else Path(i)
        if not p.is_file():
            raise ConfigError(f"{source}: sweep.inputs: no such file {i!r}")
        resolved.append(str(p))
    scenarios = []
    for k, s in enumerate(sw.get("scenarios", [])):
        where = f"{source}: sweep.scenarios[{k}]"
        if not isinstance(s, dict) or not isinstance(s.get("name"), str):
            raise ConfigError(f'{where}: expected {{ name = "canyon", seeds = [1, 2] }}')
        seeds = s.get("seeds", [1])
        if not isinstance(seeds, list) or not seeds or not all(isinstance(x, int) and x >= 0 for x in seeds):
            raise ConfigError(f"{where}: seeds: expected a list of non-negative integers")
        scenarios += [(s["name"], int(x)) for x in seeds]
    if not resolved and not scenarios:
        raise ConfigError(f"{source}: [sweep] needs inputs, scenarios or both")
    filters = sw.get("filters", ["coham"])
    if not isinstance(filters, list) or not filters:
        raise ConfigError(f"{source}: sweep.filters: expected a non-empty list")
    names = []
    for f in filters:
        name = known(f) if isinstance(f, str) else None  # the core resolves aliases (rm)
        if name is None:
            raise ConfigError(f"{source}: sweep.filters: unknown filter {f!r}; expected one of {ACCEPTED}")
        names.append(name)
    filters = list(dict.fromkeys(names))  # once each
    platform = sw.get("platform", "desdemona")
    if platform not in PLATFORMS:
        raise ConfigError(f"{source}: sweep.platform: unknown {platform!r}; expected {', '.join(PLATFORMS)}")
    grid = {k: _numbers(v, f"{source}: grid.{k}") for k, v in (doc.get("grid") or {}).items()}
    rnd = dict(doc.get("random") or {})
    n = _count(rnd.pop("n", 0), f"{source}: random.n")
    seed = _count(rnd.pop("seed", 0), f"{source}: random.seed")
    ranges = {k: _range(v, f"{source}: random.{k}", strict=False) for k, v in rnd.items()}
    both = sorted(set(grid) & set(ranges))
    if both:
        raise ConfigError(f"{source}: {both} in both [grid] and [random]: sweep each field one way")
    if ranges and n == 0:
        raise ConfigError(f"{source}: [random] has ranges but n = 0")
    _read_by_some(source, [*grid, *ranges, *(k for k in doc.get("optuna") or {} if "." in k)], filters)
    _size_check(source, grid, n if ranges else 0, filters, len(resolved) + len(scenarios), tuple(ranges))
    opt = dict(doc.get("optuna") or {})
    o_trials, o_seed, o_par = opt.pop("trials", 0), opt.pop("seed", 0), opt.pop("parallel", 0)
    o_obj = opt.pop("objectives", ["peak_cabin_rate_deg_s", "max_abs_mismatch_deg"])
    o_ranges: dict[str, tuple[float, float]] = {}
    if doc.get("optuna") is not None:
        from coham.metrics import METRIC_KEYS

        if grid or ranges:
            raise ConfigError(f"{source}: [optuna] searches on its own: leave [grid] and [random] out")
        for name, v in (("trials", o_trials), ("seed", o_seed), ("parallel", o_par)):
            _count(v, f"{source}: optuna.{name}")
        if o_trials == 0:
            raise ConfigError(f"{source}: optuna.trials: expected at least 1 trial")
        if o_trials > MAX_RUNS:
            raise ConfigError(
                f"{source}: optuna.trials: {o_trials:,} trials; at most {MAX_RUNS:,} in one sweep"
            )
        if not isinstance(o_obj, list) or not o_obj or any(k not in METRIC_KEYS for k in o_obj):
            raise ConfigError(
                f"{source}: optuna.objectives: expected measures among {', '.join(METRIC_KEYS)}"
            )
        o_ranges = {k: _range(v, f"{source}: optuna.{k}", strict=True) for k, v in opt.items()}
        if not o_ranges:
            raise ConfigError(f"{source}: [optuna] needs at least one field range to search")
    perception = sw.get("perception", False)
    if not isinstance(perception, bool):
        raise ConfigError(f"{source}: sweep.perception: expected true or false, got {perception!r}")
    spec = Spec(
        tuple(resolved), tuple(scenarios), tuple(filters), platform, grid, n, seed, ranges, source,
        o_trials, tuple(o_obj), o_seed, o_par, o_ranges, perception,
    )  # fmt: skip
    # Every point for every filter through the core's checks now, before anything is flown
    # (each filter with the fields it reads; every field is read by one of them).
    for filter in filters:
        base = default_config(platform, filter)
        for p in points_of(spec, filter):
            _apply(base, p, source)
        for name, (lo, hi) in o_ranges.items():
            if reads(filter, name):
                _apply(base, {name: lo}, source)
                _apply(base, {name: hi}, source)
    return spec


def _read_by_some(source: str, names: list[str], filters: list[str]) -> None:
    """Refuse a swept field that is unknown, or that none of the sweep's filters reads."""
    for name in names:
        if name not in FIELDS:
            raise ConfigError(f"{source}: unknown config field {name!r} (see docs/configuration.md)")
        if name.startswith("perception."):
            raise ConfigError(
                f"{source}: {name}: no cueing output depends on [perception] (the models of "
                "`coham perceive`), so every point of the sweep would be the same run"
            )
        if not any(reads(f, name) for f in filters):
            raise ConfigError(
                f"{source}: {name}: none of the sweep's filters ({', '.join(filters)}) reads "
                f"[{name.partition('.')[0]}]; it is read by {', '.join(readers(name))}"
            )


def load(path: str | Path) -> Spec:
    """Read and validate a sweep specification file."""
    p = Path(path)
    from coham.config import read_toml

    return parse(read_toml(p, "sweep file"), str(p), p.parent)


def _apply(base: CueConfig, params: dict[str, float], source: str) -> CueConfig:
    """``base`` with each dotted field set (``caz.half_width_deg``: the whole CAZ table)."""
    d = base.to_dict()
    for name, value in params.items():
        section, _, key = name.partition(".")
        if section not in d or not isinstance(d[section], dict) or key not in d[section]:
            raise ConfigError(f"{source}: unknown config field {name!r} (see docs/configuration.md)")
        if section in TABLE_X and key == TABLE_X[section]:
            raise ConfigError(f"{source}: {name}: a table's x list cannot be swept as one number")
        if isinstance(d[section][key], list):  # a table's y list: a constant
            d[section][key] = [value] * len(d[section][key])
        else:
            d[section][key] = value
    try:
        return validate(d)  # the core's own checks: a refused point fails here, before flying
    except ConfigError as e:
        raise ConfigError(f"{source}: {params}: {e}") from None


def run_id(input_digest: str, filter: str, config: dict[str, Any]) -> str:
    """A run's identity: the input's content, the filter and the full config."""
    text = json.dumps(
        {"input": input_digest, "filter": filter, "config": config}, sort_keys=True, default=str
    )
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def points(spec: Spec) -> list[dict[str, float]]:
    """Every parameter point: the grid, crossed with each random sample."""
    names = list(spec.grid)
    grid = [dict(zip(names, vals, strict=True)) for vals in itertools.product(*spec.grid.values())] or [{}]
    if not spec.random_ranges:
        return grid
    rng = np.random.default_rng(spec.random_seed)
    samples = [
        {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in spec.random_ranges.items()}
        for _ in range(spec.random_n)
    ]
    return [{**g, **r} for r in samples for g in grid]


def swept(spec: Spec) -> tuple[str, ...]:
    """Every field the sweep varies, dotted, in the order of its sections."""
    return (*spec.grid, *spec.random_ranges, *spec.optuna_ranges)


def points_of(spec: Spec, filter: str) -> list[dict[str, float]]:
    """The parameter points ``filter`` runs: :func:`points` with only the fields it reads
    (:func:`coham.filters.reads`), each distinct point once, in order."""
    keep = {k for k in swept(spec) if reads(filter, k)}
    out: dict[tuple[tuple[str, float], ...], dict[str, float]] = {}
    for p in points(spec):
        mine = {k: v for k, v in p.items() if k in keep}
        out.setdefault(tuple(mine.items()), mine)
    return list(out.values())


def runs_for(spec: Spec, filter: str, params: dict[str, float], digests: dict[str, str]) -> list[Run]:
    """The runs of one parameter point for one filter: one per input (the point's fields that
    the filter does not read are left out)."""
    params = {k: v for k, v in params.items() if reads(filter, k)}
    not_read = tuple(k for k in swept(spec) if k not in params)
    cfg = _apply(default_config(spec.platform, filter), params, spec.source).to_dict()
    inputs = list(spec.inputs) + [f"scenario:{n}:{s}" for n, s in spec.scenarios]
    return [
        Run(run_id(digests[i], filter, cfg), i, filter, spec.platform, params, cfg, spec.perception, not_read)
        for i in inputs
    ]


def expand(spec: Spec, digests: dict[str, str]) -> list[Run]:
    """Every run of the sweep; ``digests`` maps each input (log path or flight key) to the
    sha256 of its content. Each filter runs the points of the fields it reads
    (:func:`points_of`). A point a filter's config refuses is an error naming the point. Runs
    that are the same (a repeated grid value, two inputs of one content) are kept once."""
    runs: dict[str, Run] = {}
    names = swept(spec)
    for filter in spec.filters:
        base = default_config(spec.platform, filter)
        cfgs = [(p, _apply(base, p, spec.source).to_dict()) for p in points_of(spec, filter)]
        for inp in list(spec.inputs) + [f"scenario:{n}:{s}" for n, s in spec.scenarios]:
            for p, cfg in cfgs:
                not_read = tuple(k for k in names if k not in p)
                r = Run(
                    run_id(digests[inp], filter, cfg), inp, filter, spec.platform, p, cfg, spec.perception,
                    not_read,
                )  # fmt: skip
                runs.setdefault(r.run_id, r)  # the same run (a repeated value, a copied log) once
    return list(runs.values())
