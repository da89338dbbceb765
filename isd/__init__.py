"""The ISD seat-suspension application: models, road, comfort, synthesis, optimisation.

The user functions are exported here and imported on first use::

    import isd
    road = isd.Road.iso("C", 72.0)                       # ISO 8608 class C at 72 km/h
    space = isd.DesignSpace(isd.load("seat_isd_network"), isd.base_filter(road), ["k1", "b0"])
    cert = isd.certify([1, 2, 3], [1, 1, 1])             # exact positive-real test
"""
from circuits.cliutil import version as _version
from circuits.lazy import lazy_exports

__version__ = _version()

_EXPORTS = {
    # models, road and the seat's responses
    "load": "models", "bundled": "models", "base_filter": "models", "vehicle_filter": "models",
    "netlist_metrics": "models", "seat_response": "models", "Road": "road",
    "Roles": "roles", "roles_of": "roles",
    # ride-comfort metrics
    "ComfortMetrics": "comfort_metrics", "stationary_metrics": "comfort", "time_metrics": "comfort",
    "frequency_weighting": "weighting:weighting", "Weighting": "weighting",
    # many designs of a netlist, and their optimisation
    "DesignSpace": "design", "Variable": "design", "Metrics": "design",
    "Problem": "optimize", "Objective": "optimize", "Constraint": "optimize",
    "Settings": "optimize", "pso": "optimize", "evolve": "optimize", "polish": "optimize",
    "load_spec": "spec", "run_spec": "runspec:run",
    # positive-real functions and their networks
    "certify": "positive_real", "Certificate": "positive_real", "formula11": "positive_real",
    "synthesise": "synthesis", "Synthesis": "synthesis",
    "network_class": "networks", "network_classes": "networks:classes",
    # the study
    "StudyConfig": "config", "load_config": "config", "run_study": "study:run",
    "StudyResult": "study", "transmissibility_sweep": "transmissibility:transmissibility",
    # errors
    "IsdError": "errors", "InputError": "errors", "RoleError": "errors", "SpecError": "errors",
    "CheckError": "errors", "ConfigError": "config",
}
__all__ = sorted(_EXPORTS) + ["__version__"]
lazy_exports(__name__, _EXPORTS)
