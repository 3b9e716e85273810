"""The command line shared by the scripts that take a path and an optional
span of model time: `SCRIPT PATH [SPAN]`."""
import sys


def path_and_span(doc, name, default):
    """PATH and SPAN from sys.argv (SPAN defaults to `default`); exits with
    `doc` on a wrong count and with a message naming `name` on a span that
    is not a positive number of time units."""
    if len(sys.argv) not in (2, 3):
        sys.exit(doc)
    if len(sys.argv) == 2:
        return sys.argv[1], default
    try:
        span = float(sys.argv[2])
    except ValueError:
        span = float("nan")
    if not span > 0:
        sys.exit(f"{name} = {sys.argv[2]}: must be a positive number of time units")
    return sys.argv[1], span
