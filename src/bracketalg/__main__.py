from bracketalg.cli import main

raise SystemExit(main())
