"""``python -m newton_euler_ros.cli``: the ``newton_euler`` command."""

import sys

from . import main

sys.exit(main())
