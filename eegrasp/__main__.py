"""`python -m eegrasp` runs the command-line interface."""

from eegrasp.cli import main

main()
