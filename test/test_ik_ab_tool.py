"""tools/ik_ab.py, the IK of this tree against an earlier commit's, alternated: against
HEAD (the same solver) both give the same solutions on both streams; a revision git does
not know, or too few frames, is refused with a one-line reason."""
import json
from pathlib import Path
import subprocess
import sys

TOOL = Path(__file__).resolve().parents[1] / 'tools' / 'ik_ab.py'


def test_against_head_the_solutions_agree_on_both_streams(tmp_path):
    out = tmp_path / 'ab.json'
    run = subprocess.run([sys.executable, str(TOOL), '--against', 'HEAD', '--frames', '150',
                          '--repeats', '1', '--json', str(out)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    result = json.loads(out.read_text())
    assert set(result['streams']) == {'controller', 'fixed'}
    for passes in result['streams'].values():
        (figures,) = passes
        assert figures['same_solutions'] is True
        assert figures['this']['p50_us'] > 0 and figures['earlier']['p99_us'] > 0
        assert figures['p50_ratio'] > 0
    assert 'same solutions: True' in run.stderr
    assert result['machine']['speed_probe_us'] > 0


def test_an_unknown_revision_and_too_few_frames_are_refused():
    run = subprocess.run([sys.executable, str(TOOL), '--against', 'no-such-revision'],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 1 and 'no-such-revision' in run.stderr
    run = subprocess.run([sys.executable, str(TOOL), '--frames', '10'],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and '--frames' in run.stderr
