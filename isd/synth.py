"""``python -m isd.synth T.json``: synthesise T(s) (the command of :mod:`isd.synthesis.cli`)."""
from isd.synthesis.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
