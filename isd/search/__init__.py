"""Exhaustive search over spring–damper–inerter networks: enumeration of the
reduced series–parallel one-ports (:mod:`.enumerate`) and their symbolic
admittances and families (:mod:`.symbolic`)."""
from circuits.lazy import lazy_exports

# imported on first use: a command that only parses its options loads no numerics
_EXPORTS = {
    "DEFAULT_VALUES": "enumerate", "KINDS": "enumerate", "MAX_ELEMENTS": "enumerate", "admittance": "enumerate",
    "combine": "enumerate", "count": "enumerate", "element_names": "enumerate", "element_values": "enumerate",
    "expression": "enumerate", "is_leaf": "enumerate", "kind_counts": "enumerate", "leaves": "enumerate",
    "networks": "enumerate", "parse_expression": "enumerate", "size": "enumerate", "subckt": "enumerate",
}
__all__ = sorted(_EXPORTS)
lazy_exports(__name__, _EXPORTS)
