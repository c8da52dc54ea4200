"""``python -m clothfold``: the command line."""

import sys

from clothfold.cli import main

sys.exit(main())
