"""``python -m validation.cli``: the ``decorval`` command."""
import sys

from . import main

sys.exit(main())
