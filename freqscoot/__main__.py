import sys

from .cli import main

if __name__ == "__main__":      # `python -m freqscoot`; importing it (e.g. the docs' autosummary) runs nothing
    sys.exit(main())
