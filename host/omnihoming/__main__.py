from omnihoming.cli import main

raise SystemExit(main())
