"""``python -m bearstudy``: the command line (``bearstudy --help``)."""

import sys

from .cli import main

sys.exit(main())
