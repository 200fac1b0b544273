"""``python -m subsymbolic`` runs the command line."""

from subsymbolic.cli import main

main()
