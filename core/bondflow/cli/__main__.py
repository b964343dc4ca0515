import sys

from . import main

if __name__ == "__main__":  # (a worker process started by spawn or forkserver imports this module again)
    sys.exit(main())
