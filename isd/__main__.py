from isd.study.cli import main

raise SystemExit(main())
