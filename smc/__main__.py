"""``python -m smc`` runs the command line."""

from smc.cli.entry import main

main()
