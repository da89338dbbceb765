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
    "load": "seat.models", "bundled": "seat.models", "base_filter": "seat.models", "vehicle_filter": "seat.models",
    "netlist_metrics": "seat.models", "seat_response": "seat.models", "Road": "ride.road",
    "Roles": "seat.roles", "roles_of": "seat.roles",
    # ride-comfort metrics
    "ComfortMetrics": "ride.comfort_metrics", "stationary_metrics": "ride.comfort", "time_metrics": "ride.comfort",
    "frequency_weighting": "ride.weighting:weighting", "Weighting": "ride.weighting",
    # many designs of a netlist, and their optimisation
    "DesignSpace": "design.space", "Variable": "design.space", "Metrics": "design.space",
    "Problem": "design.optimize", "Objective": "design.optimize", "Constraint": "design.optimize",
    "OptimizationResult": "design.optimize",
    "Settings": "design.optimize", "pso": "design.optimize", "evolve": "design.optimize", "polish": "design.polish",
    "load_spec": "design.spec", "run_spec": "design.runspec:run",
    # positive-real functions and their networks
    "certify": "synthesis.positive_real", "Certificate": "synthesis.positive_real", "formula11": "synthesis.positive_real",
    "synthesise": "synthesis", "Synthesis": "synthesis",
    "network_class": "design.networks", "network_classes": "design.networks:classes",
    # the study
    "StudyConfig": "study.config", "load_config": "study.config", "run_study": "study.pipeline:run",
    "StudyResult": "study.pipeline", "transmissibility_sweep": "seat.transmissibility:transmissibility",
    # errors
    "IsdError": "errors", "InputError": "errors", "RoleError": "errors", "SpecError": "errors",
    "CheckError": "errors", "ConfigError": "study.config",
}
__all__ = sorted(_EXPORTS) + ["__version__"]
lazy_exports(__name__, _EXPORTS)
