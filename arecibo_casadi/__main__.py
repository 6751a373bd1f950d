"""``python -m arecibo_casadi`` is the ``arecibo`` command."""

import sys

from arecibo_casadi.cli import main

sys.exit(main())
