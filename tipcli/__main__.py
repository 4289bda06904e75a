"""``python -m tipcli`` runs the command line."""
from tipcli.launch import main

if __name__ == "__main__":
    main()
