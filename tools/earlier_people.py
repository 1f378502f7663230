"""The closed loop on the synthetic people of an earlier release, so that "the synthetic
results do not get worse" compares the same people: the generator has since been
calibrated to real handshakes (people meet higher and reach faster), and the earlier
figures (Pepper 0.0047, Elenoide 0.0181, Romeo 0.0051 m) were measured on its earlier
people, with the robots placed for them.

The earlier code (commit EARLIER, from this repository's history, unpacked by `git
archive` into a temporary folder) makes its training corpus with the shipped models'
command (630 recordings, seed 2026) and cuts it into episodes; the current models and
controller then run on its held-out performers, each robot at the placement its profile
had then (so the reachable partners are the same ones). About 3 minutes on 2 cores.

    python tools/earlier_people.py --json results/evaluation_earlier_people.json
"""
import argparse
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

import yaml

#: The release whose results the issue's "not worse" figures are.
EARLIER = '5a9587a'
#: Its figures: mean final error (m) of promp_lstm over the reachable partners.
EARLIER_FIGURES = {'pepper': 0.0047, 'elenoide': 0.0181, 'romeo': 0.0051}
ROOT = Path(__file__).resolve().parents[1]


def unpack(commit, folder):
    archive = subprocess.run(['git', '-C', str(ROOT), 'archive', commit],
                             check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', str(folder)], input=archive, check=True)


def earlier_episodes(code, out):
    """Run the earlier release's synth and dataset commands; returns the episodes file."""
    env = dict(os.environ, PYTHONPATH=str(code))
    corpus = code / 'data' / 'train_corpus'
    for args in (['synth', '--out', str(corpus), '--count', '630', '--seed', '2026'],
                 ['dataset', '--ntu-dir', str(corpus), '--out', str(out), '--report',
                  str(code / 'data' / 'dataset_report.json')]):
        subprocess.run([sys.executable, '-m', 'handshake_ros.cli.main', *args], cwd=code,
                       env=env, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
    return out


def placed_profile(name, earlier_code, folder):
    """The current profile `name` with the placement it had in the earlier release."""
    current = yaml.safe_load((ROOT / 'config' / 'robots' / f'{name}.yaml').read_text())
    earlier = yaml.safe_load((earlier_code / 'config' / 'robots' / f'{name}.yaml').read_text())
    current['robot']['placement'] = earlier['robot']['placement']
    path = folder / f'{name}.yaml'
    path.write_text(yaml.safe_dump(current, sort_keys=False))
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--json', required=True, help='where the evaluation goes')
    parser.add_argument('--models', help='models to evaluate (default: shipped)')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as temp:
        temp = Path(temp)
        code = temp / 'earlier'
        code.mkdir()
        unpack(EARLIER, code)
        episodes = earlier_episodes(code, temp / 'earlier_episodes.npz')
        profiles = [placed_profile(name, code, temp) for name in EARLIER_FIGURES]
        command = [shutil.which('handshake') or 'handshake', 'evaluate', '--data',
                   str(episodes), '--robot', ','.join(map(str, profiles)), '--methods',
                   'promp_lstm', '--out', str(temp / 'eval'), '--quiet']
        if args.models:
            command += ['--models', args.models]
        subprocess.run(command, check=True)
        result = json.loads((temp / 'eval' / 'evaluation.json').read_text())
    result['data'] = (f'the synthetic people of commit {EARLIER} (its `handshake synth --count '
                      '630 --seed 2026` and `handshake dataset`), held-out performers')
    result['earlier_release'] = {'commit': EARLIER, 'final_error_m': EARLIER_FIGURES}
    Path(args.json).write_text(json.dumps(result, indent=1) + '\n')
    print(f'wrote {args.json}')


if __name__ == '__main__':
    main()
