"""One colour per filter, and the signal colours, for every figure and the report.

The palette is Okabe and Ito's (2008), chosen because it stays distinguishable under the
common colour-vision deficiencies and in greyscale print; the mapping lives here only, so a
filter is drawn in the same colour in the matplotlib figures, the HTML report and the rating
charts. θ_true is black (a reference, not a filter), never a near-copy of Rocket Man's blue.

The filters themselves and how legends name them come from the core's registry
(:mod:`coham.filters`); only their colours are kept here, by name (a test checks every filter
of the registry has one).
"""

from __future__ import annotations

import hashlib

from coham import filters as _filters

#: Okabe-Ito colours by name.
OKABE_ITO: dict[str, str] = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}

#: Filter -> colour (bounds of every objective share one: they are references too).
FILTER_COLOR: dict[str, str] = {
    "rocketman": OKABE_ITO["blue"],
    "coham": OKABE_ITO["vermillion"],
    "coham-smooth": OKABE_ITO["bluish_green"],
    "predictive": OKABE_ITO["reddish_purple"],
    "bound": "#555555",
}
#: Filter -> how legends and tables name it (the registry's labels).
FILTER_LABEL: dict[str, str] = {f.name: f.label for f in _filters.REGISTRY}
#: Experiment conditions (``coham experiment``) are filters under short names (the registry's).
CONDITION_FILTER: dict[str, str] = _filters.CONDITION_FILTER

#: Signals that are not a filter's output.
SIGNAL_COLOR: dict[str, str] = {
    "theta_true": OKABE_ITO["black"],
    "nz_aircraft": "#999999",
    "g_act": OKABE_ITO["black"],
    "g_lead": OKABE_ITO["orange"],
    "g_max_unf": OKABE_ITO["sky_blue"],
    "g_max": OKABE_ITO["black"],
    "u_cmd": OKABE_ITO["vermillion"],
    "caz": "#777777",
    "omega": "#666666",
    # The hypothetical onset curves (fig. lead/lag/TTPF) are not filters either.
    "nominal": OKABE_ITO["black"],
    "lead": OKABE_ITO["orange"],
    "lag": OKABE_ITO["sky_blue"],
    "ttpf": OKABE_ITO["bluish_green"],
}
#: Colours, in order, for categories that are not filters (flights, G-levels, methods): the
#: Okabe-Ito palette less its yellow (too light on white), black first.
CATEGORICAL: tuple[str, ...] = (
    OKABE_ITO["black"],
    OKABE_ITO["orange"],
    OKABE_ITO["sky_blue"],
    OKABE_ITO["bluish_green"],
    OKABE_ITO["reddish_purple"],
    OKABE_ITO["blue"],
    OKABE_ITO["vermillion"],
    "#999999",
)
#: Colours for a filter this module does not know (a file without provenance): picked by a
#: stable hash of its name, so it keeps its colour from one figure to the next.
_SPARE = ("#8C564B", "#7F7F7F", "#BCBD22", "#17BECF", OKABE_ITO["sky_blue"], OKABE_ITO["orange"])

#: Line styles for telling runs of one filter apart (matplotlib and plotly names).
DASHES_MPL = ("-", "--", ":", "-.")
DASHES_PLOTLY = ("solid", "dash", "dot", "dashdot")


def base_filter(filter: str) -> str:
    """``bound-peak-rate`` -> ``bound``; other filters unchanged."""
    return "bound" if filter.startswith("bound") else filter


def color(filter: str) -> str:
    """The colour of a filter's curves, everywhere."""
    known = FILTER_COLOR.get(base_filter(filter))
    if known is not None:
        return known
    digest = hashlib.sha256(filter.encode()).digest()[0]
    return _SPARE[digest % len(_SPARE)]


def label(filter: str) -> str:
    """How a filter is named in legends (``bound-peak-rate`` -> ``bound (peak-rate)``)."""
    if filter.startswith("bound-"):
        return f"bound ({filter[len('bound-') :]})"
    return FILTER_LABEL.get(filter, filter)


def dash_mpl(i: int) -> str:
    """The i-th matplotlib line style (runs of one filter, or flights)."""
    return DASHES_MPL[i % len(DASHES_MPL)]


def dash_plotly(i: int) -> str:
    """The i-th plotly dash style."""
    return DASHES_PLOTLY[i % len(DASHES_PLOTLY)]


#: matplotlib defaults for paper-grade figures (fonts readable at column width, no top/right
#: spines, light grid, a tight bounding box so nothing is cut off).
RC_PARAMS: dict[str, object] = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "figure.dpi": 100,
    "savefig.bbox": "tight",
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
}
