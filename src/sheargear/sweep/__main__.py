"""python -m sheargear.sweep: one sweep point, its spec read from stdin (executor.point_main)."""

import sys

from sheargear.sweep.executor import point_main

sys.exit(point_main())
