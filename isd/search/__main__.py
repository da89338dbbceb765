import os
import sys

from isd.search.cli import main

if __name__ == "__main__":  # not when a spawned worker process imports this module
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:  # the reader of stdout went away (e.g. '| head')
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 0
    raise SystemExit(code)
