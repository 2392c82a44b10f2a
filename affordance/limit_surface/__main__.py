"""``python -m affordance.limit_surface [--check]``: regenerate ``approximators.json``.

Re-fits the [Costanzo] approximators of the built-in pressure shapes to the exact
integrals and writes them atomically (see :func:`.approximators.main`); with
``--check`` it only compares them with the shipped file.
"""

from affordance.limit_surface.approximators import main

raise SystemExit(main())
