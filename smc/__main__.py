"""``python -m smc`` runs the command line."""

from smc.cli.main import main

main()
