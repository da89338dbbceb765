"""Design: many designs of a netlist at once, the optimisers, the TOML specification and
the network classes as design variables."""
