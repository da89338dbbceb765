"""``python -m isd.optimize SPEC.toml``: optimise a netlist's design variables (the
command of :mod:`isd.design.cli`)."""
from isd.design.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
