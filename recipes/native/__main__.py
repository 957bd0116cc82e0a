"""`python -m recipes.native [--force]`: build the kernel library (see the package)."""

import sys

from . import main

sys.exit(main())
