"""Progress of long work on stderr, only when stderr is a terminal: a log file or a CI run
gets the result lines, not a bar redrawn thousands of times."""
import sys

from tqdm import tqdm


def progress_bar(iterable=None, *, total=None, desc=None, unit='it', quiet=False):
    """A tqdm bar on stderr; `quiet` (a command's --quiet) hides it on a terminal too."""
    return tqdm(iterable, total=total, desc=desc, unit=unit, file=sys.stderr,
                disable=True if quiet else None, dynamic_ncols=True)
