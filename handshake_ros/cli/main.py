"""`handshake`: the command line of handshake_ros, one sub-command per job.

Each command module builds its parser from light modules only (no torch, scipy,
matplotlib, pybullet, Pinocchio or rosbags: test/test_cli_startup.py) and imports what
its work needs when it runs, so that `handshake --help` answers at once."""
import argparse
import sys

from handshake_ros.cli import (bench_command, compare_command, dataset_command,
                               demo_command, evaluate_command, profile_command,
                               replay_command, results_command, synth_command, train_command)

COMMANDS = (demo_command, synth_command, dataset_command, train_command, evaluate_command,
            replay_command, bench_command, results_command, compare_command, profile_command)


def build_parser():
    parser = argparse.ArgumentParser(
        prog='handshake',
        description='Learn human-like handshake reaching from human-human skeleton '
                    'recordings (NTU RGB+D format) and run it on humanoid robots.')
    sub = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args) or 0
    except ModuleNotFoundError as error:
        if error.name != 'torch':
            raise
        print(f'handshake {args.command}: error: this command needs torch: pip install '
              f"torch==2.13.0 (a CPU build), or the package's [train] extra", file=sys.stderr)
        return 2
    except (ValueError, OSError) as error:
        print(f'handshake {args.command}: error: {error}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
