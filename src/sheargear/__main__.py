"""python -m sheargear: the command line."""

from sheargear.cli import main

main()
