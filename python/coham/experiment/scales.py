"""The rating scales of the paper (section "Questionnaire"); for every score, lower is better."""

from __future__ import annotations

from coham.filters import CONDITION_FILTER

#: Every study condition a round can be flown and rated under: the filter registry's
#: (``conditions`` in ``filter_set!``; each names one filter): ``rm``, ``coham``, ``smooth``
#: (coham-smooth), ``predictive``. The database accepts these since schema version 4.
STUDY_CONDITIONS: tuple[str, ...] = tuple(CONDITION_FILTER)
#: The paper's two conditions, which its tables and rating charts compare (C1, C2), and its
#: labels for them.
CONDITIONS: tuple[str, ...] = ("rm", "coham")
PAPER_CONDITIONS: tuple[str, ...] = CONDITIONS
PAPER_LABEL = {"rm": "C1", "coham": "C2"}

#: MIsery SCale (Wertheim et al.): 0-10; a rating of MISC_ABORT or more aborts the session.
MISC: dict[int, str] = {
    0: "no problems",
    1: "uneasiness (no typical symptoms)",
    2: "dizziness, warmth, headache, stomach awareness, sweating: vague",
    3: "dizziness, warmth, headache, stomach awareness, sweating: slight",
    4: "dizziness, warmth, headache, stomach awareness, sweating: fairly",
    5: "dizziness, warmth, headache, stomach awareness, sweating: severe",
    6: "nausea: slight",
    7: "nausea: fairly",
    8: "nausea: severe",
    9: "retching",
    10: "vomiting",
}
MISC_ABORT = 5
#: Where in a round MISC is asked: canyon entry (A, before the dive-in) and exit (B).
MISC_POINTS: tuple[str, ...] = ("A", "B")

#: Accumulated Well-being Scale, 0-5, per metric.
AWS: dict[int, str] = {
    0: "no symptoms experienced",
    1: "slight symptoms experienced (not always recognizable)",
    2: "mild effect experienced (recognizable)",
    3: "moderate to mildly experienced",
    4: "moderate but was able to continue",
    5: "unbearable wanted to stop",
}
AWS_METRICS: tuple[str, ...] = ("sickness", "dizziness", "bearability")

#: Preference-Based Well-being Scores: which filter of the comparison was preferred.
PBWS_CATEGORIES: tuple[str, ...] = ("sickness", "dizziness", "bearability", "comfort")
CHOICES: tuple[str, ...] = ("first", "second", "neither")

#: Accumulated Level of Alignment Coherency, 0-5.
ALAC: dict[int, str] = {
    0: "absolutely coherent: G-vector spot on; deviation impossible to detect",
    1: "almost always coherent: G-vector almost always spot on; very hard",
    2: "fairly coherent: true most of the time, sometimes too far tilted; hard",
    3: "moderately coherent: true most of the time, sometimes too far tilted; moderate",
    4: "fairly incoherent: G-vector is not true most of the time; easy",
    5: "not coherent: G-vector always too far tilted; very easy",
}

#: G-Alignment Mismatch Score: body tilt experienced with which filter(s), and per direction a
#: magnitude band.
AMS_EXPERIENCED: tuple[str, ...] = ("none", "first", "second", "both")
AMS_DIRECTIONS: tuple[str, ...] = ("forward", "backward", "left", "right")
AMS_BANDS: tuple[str, ...] = ("none", "0-5", "5-10", ">10")

#: Overall preference verdict.
PREFERENCES: tuple[str, ...] = ("first", "second", "none")

#: Simulators of a session.
SIMULATORS: tuple[str, ...] = ("dome", "centrifuge")
COMPARISONS: tuple[str, ...] = ("R1", "R2")

#: Axes of a tilt-detection trial.
TILT_AXES: tuple[str, ...] = ("pitch", "roll")
