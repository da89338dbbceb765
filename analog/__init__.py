"""Numerics on netlists: MNA assembly, AC, transient, noise and stationary random response.

The user functions are exported here and imported on first use (so
``python -m analog`` starts without loading what it does not run)::

    import analog, circuits
    net = circuits.parse_file("rc.net")
    res = analog.ac(net)                 # AcResult: res["v(out)"], res.to_csv(...), res.plot(...)
"""
from circuits.lazy import lazy_exports

from .quiet_scipy import install as _install_quiet_scipy

# scipy's first import then skips numpy's test and f2py packages (0.3 s of every run)
_install_quiet_scipy()

_EXPORTS = {
    # analyses
    "ac": "ac", "tran": "transient", "noise": "noise", "op": "op", "pz": "pz", "sens": "sens",
    "sp": "sp", "admittance": "immittance", "impedance": "immittance",
    "sweep_frequencies": "sweep",
    # results
    "AcResult": "results", "OpResult": "results", "TranResult": "transient",
    "NoiseResult": "noise", "PzResult": "pz", "SensResult": "sens", "SpResult": "sp",
    "Stationary": "stochastic",
    # equations and their state space
    "assemble": "mna", "MnaSystem": "mna", "MnaStamper": "mna", "state_space": "statespace",
    "StateSpace": "statespace",
    # random response
    "ShapingFilter": "stochastic", "stationary": "stochastic", "simulate": "stochastic",
    "solve_lyapunov": "stochastic",
    # many designs at once
    "BatchAssembler": "batch", "BatchSystem": "batch", "assemble_batch": "batch",
    "Reducer": "reduction", "BatchStateSpace": "reduction", "variances": "lyapunov",
    # ngspice as the reference simulator
    "run_ngspice": "ngspice:run", "find_ngspice": "ngspice", "NgspiceResult": "ngspice",
    # errors
    "AnalogError": "errors", "SingularCircuitError": "errors", "AnalysisError": "errors",
    "NgspiceError": "ngspice", "NgspiceNotFound": "ngspice",
}
__all__ = sorted(_EXPORTS)
lazy_exports(__name__, _EXPORTS)
