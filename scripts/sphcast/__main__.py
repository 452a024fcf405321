"""python -m sphcast: the sphcast command line."""

import sys

from .cli import main

sys.exit(main())
