"""The seat as a netlist: declared roles, the bundled models and their responses, the
declared network T(s) and the transmissibility sweep."""
