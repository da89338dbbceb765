"""``python -m isd.study``: the study (the command of :mod:`isd.study.cli`)."""
from isd.study.cli import main

raise SystemExit(main())
