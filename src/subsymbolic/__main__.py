"""``python -m subsymbolic`` runs the command line."""

from subsymbolic._entry import main

if __name__ == "__main__":
    main()
