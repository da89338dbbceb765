"""The nonlinear core: Newton–Raphson DC and variable-step transient on MNA.

The linear part of a netlist is assembled as everywhere else
(:func:`analog.mna.assemble`: ``G x + C dx/dt = B u``); the nonlinear
elements (diodes, switches, behavioural sources) are evaluated in vectorised
*device groups* (:mod:`analog.nonlinear.device`), one per element kind, and add
their currents, charges and exact Jacobians to it:

    G x + f(x) + d/dt (C x + q(x)) = B u(t)

The exact linear path stays the default for linear circuits and is never
slowed by this package (nothing here is imported for a linear deck).
"""
