"""python -m sheargear.cli: the command line."""

from sheargear.cli import main

main()
