"""``python -m spinax.bench``."""

from ._cli import main

raise SystemExit(main())
