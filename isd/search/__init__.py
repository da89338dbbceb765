"""Exhaustive search over spring–damper–inerter networks: enumeration of the
reduced series–parallel one-ports (:mod:`.enumerate`) and their symbolic
admittances and families (:mod:`.symbolic`)."""
from isd.search.enumerate import (
                        DEFAULT_VALUES,
                        KINDS,
                        MAX_ELEMENTS,
                        admittance,
                        combine,
                        count,
                        element_names,
                        element_values,
                        expression,
                        is_leaf,
                        kind_counts,
                        leaves,
                        networks,
                        parse_expression,
                        size,
                        subckt,
)

__all__ = ["DEFAULT_VALUES", "KINDS", "MAX_ELEMENTS", "admittance", "combine", "count",
           "element_names", "element_values", "expression", "is_leaf", "kind_counts", "leaves",
           "networks", "parse_expression", "size", "subckt"]
