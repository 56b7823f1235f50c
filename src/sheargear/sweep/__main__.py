"""python -m sheargear.sweep: one sweep point, its spec read from stdin (sweep.core.point_main)."""

import sys

from sheargear.sweep.core import point_main

sys.exit(point_main())
