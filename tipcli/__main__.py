"""``python -m tipcli`` runs the command line."""
from tipcli.cli import main

if __name__ == "__main__":
    main()
