"""Wall time and peak memory of `handshake --help` and `handshake COMMAND --help`, each a
new process, as a user on a robot's computer waits for it.

    python tools/cli_startup.py --repeats 5 --json results/cli_startup.json
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time

from handshake_ros.benchmarks.report import write_report
from handshake_ros.cli.main import COMMANDS

GOAL_S = 1.0
GOAL_MB = 100.0


def run_once(arguments):
    """(seconds, peak RSS in MB) of one `handshake ARGUMENTS`, its output discarded."""
    start = time.perf_counter()
    child = subprocess.Popen(arguments, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    seconds = time.perf_counter() - start
    error = child.stderr.read().decode(errors='replace')
    child.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0 or error:
        raise RuntimeError(f'{" ".join(arguments)}: exit {status}, stderr {error!r}')
    return seconds, usage.ru_maxrss / 1024.0     # ru_maxrss is in KiB on Linux


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--repeats', type=int, default=5,
                        help='runs of each command (default: %(default)s)')
    parser.add_argument('--json', help='write the figures here')
    args = parser.parse_args(argv)
    script = shutil.which('handshake')
    if script is None:
        sys.exit('the handshake console script is not on PATH (pip install -e .)')
    names = [module.__name__.rsplit('.', 1)[1].removesuffix('_command')
             for module in COMMANDS]
    result = {'command': 'python tools/cli_startup.py ' + ' '.join(sys.argv[1:]),
              'goal_s': GOAL_S, 'goal_mb': GOAL_MB, 'commands': {}}
    for name in [None, *names]:
        arguments = [script, *([name] if name else []), '--help']
        runs = [run_once(arguments) for _ in range(args.repeats)]
        label = 'handshake ' + ' '.join(arguments[1:])
        seconds, memory = [r[0] for r in runs], [r[1] for r in runs]
        result['commands'][label] = {'median_s': round(statistics.median(seconds), 3),
                                     'max_s': round(max(seconds), 3),
                                     'peak_rss_mb': round(max(memory), 1)}
        print(f'{label:<28} median {statistics.median(seconds):.3f} s, max '
              f'{max(seconds):.3f} s, peak RSS {max(memory):.0f} MB', file=sys.stderr)
    write_report(result, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
