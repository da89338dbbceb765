"""Passive network synthesis of positive-real mechanical admittances T(s).

``synthesise(num, den, form="auto")`` certifies T(s) (:mod:`isd.synthesis.positive_real`),
realises it as springs, dampers and inerters and verifies the result by an exact
round trip.  Closed forms for first-order and regular biquadratic functions
(:mod:`.catalogue`, Jiang & Smith's five-element networks including the study's
Fig. 3), the general engine (:mod:`.general`: Foster preamble, extraction,
Bott–Duffin) and Foster/Cauer forms (:mod:`.foster`).
"""
from isd.synthesis.catalogue import FIVE_ELEMENT, Form
from isd.synthesis.general import SynthesisFailure
from isd.synthesis.network import UNITS, Element, Leaf, Network, Parallel, Series, from_tree
from isd.synthesis.synthesise import (
                         FORMS,
                         FormNotApplicable,
                         NotPositiveReal,
                         Synthesis,
                         SynthesisError,
                         round_trip_residual,
                         synthesise,
)

__all__ = ["FIVE_ELEMENT", "Form", "SynthesisFailure", "UNITS", "Element", "Leaf", "Network",
           "Parallel", "Series", "from_tree", "FORMS", "FormNotApplicable", "NotPositiveReal",
           "Synthesis", "SynthesisError", "round_trip_residual", "synthesise"]
