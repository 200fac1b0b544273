"""``python -m subsymbolic`` runs the command line."""

from subsymbolic.cli import main

if __name__ == "__main__":
    main()
