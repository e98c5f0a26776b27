"""``python -m attitude_lab`` is the ``attitude-lab`` command."""

import sys

from attitude_lab.cli import main

sys.exit(main())
