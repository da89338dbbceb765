"""Passive network synthesis of positive-real mechanical admittances T(s).

``synthesise(num, den, form="auto")`` certifies T(s) (:mod:`isd.synthesis.positive_real`),
realises it as springs, dampers and inerters and verifies the result by an exact
round trip.  Closed forms for first-order and regular biquadratic functions
(:mod:`.catalogue`, Jiang & Smith's five-element networks including the study's
Fig. 3), the general engine (:mod:`.general`: Foster preamble, extraction,
Bott–Duffin) and Foster/Cauer forms (:mod:`.foster`).
"""
from circuits.lazy import lazy_exports

# imported on first use: sympy and the engines load only when a synthesis is asked for
_EXPORTS = {
    "FIVE_ELEMENT": "catalogue", "Form": "catalogue", "SynthesisFailure": "general", "UNITS": "network",
    "Element": "network", "Leaf": "network", "Network": "network", "Parallel": "network",
    "Series": "network", "from_tree": "network", "FORMS": "synthesise", "FormNotApplicable": "synthesise",
    "NotPositiveReal": "synthesise", "Synthesis": "synthesise", "SynthesisError": "synthesise", "round_trip_residual": "synthesise",
    "synthesise": "synthesise",
}
__all__ = sorted(_EXPORTS)
lazy_exports(__name__, _EXPORTS)
