"""The filter registry, read from the core: every cueing filter and what the toolkit knows of it.

Each filter is declared once, in ``filter_set!``'s list in
``crates/coham-core/src/filters/mod.rs`` (``coham._core.filters()``): its name and aliases, its
display name, its column prefix, the config sections of its own that its build reads, the study
conditions that name it, whether it is one of the paper's algorithms as written, whether it
states guarantees, and its doc. The CLI, the sweeps, the experiment tools, the bound, the run
format and the figures read it here instead of keeping lists of their own; a name or alias is
resolved by the core (``FilterKind::from_name``), never here.

>>> canonical("rm")
'rocketman'
>>> [f.prefix for f in REGISTRY]
['rm', 'coham', 'smooth', 'predictive']
>>> reads("rocketman", "coham_smooth.guard_margin_deg"), reads("predictive", "coham_smooth")
(False, True)
"""

from __future__ import annotations

from dataclasses import dataclass

from coham import _core
from coham.errors import ConfigError, did_you_mean


@dataclass(frozen=True)
class FilterInfo:
    """One filter's entry in the registry (``coham._core.filters()``)."""

    #: Its id (its index; the core's ``FilterKind`` and the C ABI's).
    id: int
    #: Its name, as config files, the CLI and provenance spell it.
    name: str
    #: Other names the core accepts for it (``rm``).
    aliases: tuple[str, ...]
    #: How figures, legends and tables name it.
    label: str
    #: Its column prefix in a table of several filters' runs (``rm_theta_cabin_deg``), and its
    #: key in a simulation's summary.
    prefix: str
    #: The config sections of its own that its build reads (see :func:`reads`).
    sections: tuple[str, ...]
    #: The study conditions (``coham experiment``) that name it.
    conditions: tuple[str, ...]
    #: One of the paper's algorithms as written (unconditioned under ``conditioning.mode = "auto"``).
    paper: bool
    #: It states guarantees on a limited platform (``coham corpus score`` checks them).
    guaranteed: bool
    #: What it does.
    doc: str


def _entry(d: dict) -> FilterInfo:
    return FilterInfo(
        id=int(d["id"]),
        name=str(d["name"]),
        aliases=tuple(d["aliases"]),
        label=str(d["label"]),
        prefix=str(d["prefix"]),
        sections=tuple(d["sections"]),
        conditions=tuple(d["conditions"]),
        paper=bool(d["paper"]),
        guaranteed=bool(d["guaranteed"]),
        doc=str(d["doc"]),
    )


#: Every filter, in id order.
REGISTRY: tuple[FilterInfo, ...] = tuple(_entry(d) for d in _core.filters())
#: Their names, in id order.
NAMES: tuple[str, ...] = tuple(f.name for f in REGISTRY)
#: Each filter's entry by its name.
BY_NAME: dict[str, FilterInfo] = {f.name: f for f in REGISTRY}
#: Each filter's column prefix by its name (``{"rocketman": "rm", ...}``).
PREFIXES: dict[str, str] = {f.name: f.prefix for f in REGISTRY}
#: The filter each study condition names (``{"rm": "rocketman", "coham": "coham"}``).
CONDITION_FILTER: dict[str, str] = {c: f.name for f in REGISTRY for c in f.conditions}
#: The paper's algorithms as written (Rocket Man, COHAM), in id order.
PAPER: tuple[str, ...] = tuple(f.name for f in REGISTRY if f.paper)
#: The filters that state guarantees (checked by ``coham corpus score``), in id order.
GUARANTEED: tuple[str, ...] = tuple(f.name for f in REGISTRY if f.guaranteed)
#: Config sections some filter lists as its own; every other section applies to every filter.
OWN_SECTIONS: frozenset[str] = frozenset(s for f in REGISTRY for s in f.sections)
#: The names and aliases the core accepts, for help and messages
#: (``rocketman (or rm), coham, coham-smooth, predictive``).
ACCEPTED: str = _core.FILTERS_ACCEPTED


def canonical(name: str, field: str = "filter") -> str:
    """The registry's name of ``name`` (a name or an alias: ``rm`` -> ``rocketman``), resolved
    by the core; :class:`~coham.errors.ConfigError` naming ``field`` and listing the accepted
    names and aliases otherwise."""
    try:
        return _core.filter_name(name)
    except (TypeError, ValueError):
        names = [n for f in REGISTRY for n in (f.name, *f.aliases)]
        hint = did_you_mean(name, names) if isinstance(name, str) else ""
        raise ConfigError(f"{field}: expected one of {ACCEPTED}; got {name!r}{hint}") from None


def known(name: str) -> str | None:
    """The registry's name of ``name`` (a name or an alias), or None for anything else (a
    bound's ``bound-peak-rate``, a file's stem)."""
    try:
        return _core.filter_name(name)
    except (TypeError, ValueError):
        return None


def info(name: str) -> FilterInfo:
    """The registry entry of a filter name or alias (:func:`canonical`)."""
    return BY_NAME[canonical(name)]


def reads(filter: str, field: str) -> bool:
    """Does ``filter``'s run depend on config ``field`` (dotted, ``coham_smooth.guard_margin_deg``,
    or a bare section)? A field of a section some filter lists as its own (:data:`OWN_SECTIONS`)
    is read only by the filters that list it; every other section (``platform``, ``caz``,
    ``g_scale``, ``conditioning``...) by every filter. A sweep crosses a field only with the
    filters that read it."""
    section = field.partition(".")[0]
    return section not in OWN_SECTIONS or section in info(filter).sections


def readers(field: str) -> tuple[str, ...]:
    """The filters that read config ``field`` (:func:`reads`), in id order."""
    return tuple(f for f in NAMES if reads(f, field))
