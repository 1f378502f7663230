"""pybullet without its banner: importing it writes its build time to stderr from C, on
every command that touches the fake robot, which reads like a warning. The import runs
with file descriptor 2 on a temporary file; whatever else was written there meanwhile is
passed on."""
import os
import sys
import tempfile

BANNER_PREFIX = b'pybullet build time:'


def import_pybullet():
    """The pybullet module, imported with its banner dropped."""
    if 'pybullet' in sys.modules:
        return sys.modules['pybullet']
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), 2)
        try:
            import pybullet
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        caught.seek(0)
        kept = [line for line in caught.read().splitlines(keepends=True)
                if not line.startswith(BANNER_PREFIX)]
    if kept:
        sys.stderr.write(b''.join(kept).decode(errors='replace'))
    return pybullet
