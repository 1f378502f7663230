"""The README's results section is generated from results/*.json and agrees with it."""
import json
from pathlib import Path
import shutil

import pytest

from handshake_ros.cli.main import main
from handshake_ros.evaluation.results_section import (BEGIN, END, replace_section,
                                                      results_markdown)

ROOT = Path(__file__).resolve().parents[1]


def test_readme_results_section_is_in_step_with_results_folder():
    assert main(['results', '--from', str(ROOT / 'results'), '--readme',
                 str(ROOT / 'README.md'), '--check']) == 0


def test_section_numbers_come_from_the_files(tmp_path):
    folder = tmp_path / 'results'
    shutil.copytree(ROOT / 'results', folder)
    text = results_markdown(folder)
    assert text.startswith(BEGIN) and text.endswith(END)
    bench = json.loads((folder / 'bench.json').read_text())
    assert f'{bench["total"]["p99_us"]:.1f}' in text
    bench['total']['p99_us'] = 123456.7
    (folder / 'bench.json').write_text(json.dumps(bench))
    assert '123456.7' in results_markdown(folder)
    readme = tmp_path / 'README.md'
    readme.write_text(f'intro\n{BEGIN}\nold\n{END}\noutro\n')
    assert main(['results', '--from', str(folder), '--readme', str(readme), '--check']) == 1
    assert main(['results', '--from', str(folder), '--readme', str(readme)]) == 0
    assert '123456.7' in readme.read_text() and readme.read_text().endswith('outro\n')


def test_missing_markers_or_files_give_clear_errors(tmp_path):
    with pytest.raises(ValueError, match='no results markers'):
        replace_section('no markers here', 'x')
    with pytest.raises(FileNotFoundError, match='refresh_results'):
        results_markdown(tmp_path)


def test_the_onset_reference_comes_from_the_onset_benchmark_when_there(tmp_path):
    folder = tmp_path / 'results'
    shutil.copytree(ROOT / 'results', folder)
    (folder / 'onset_benchmark.json').unlink(missing_ok=True)
    assert 'Motion onset' not in results_markdown(folder)
    report = {'source': '3 synthetic reaches', 'start_rule_m': 0.01,
              'bound_frames': {'hand': 8.0, 'skeleton_15': 5.0, 'kinect_25': 4.0},
              'human_start_s': {'initiator': {'mean': 0.1234}, 'responder': {'mean': 0.4321}}}
    (folder / 'onset_benchmark.json').write_text(json.dumps(report))
    text = results_markdown(folder)
    assert 'Motion onset' in text and '(0.133 s)' in text
    goal = next(line for line in text.splitlines() if 'onset delay <= 0.15' in line)
    assert '0.123 s' in goal and '0.432 s' in goal


def test_not_worse_is_judged_on_the_earlier_people_when_they_were_measured(tmp_path):
    folder = tmp_path / 'results'
    shutil.copytree(ROOT / 'results', folder)
    (folder / 'evaluation_earlier_people.json').unlink(missing_ok=True)
    goal = next(line for line in results_markdown(folder).splitlines()
                if 'not worse than before' in line)
    assert 'calibrated people' in goal and 'same people' not in goal
    earlier = {'earlier_release': {'commit': 'abc', 'final_error_m': {'pepper': 0.005}},
               'robots': {'pepper': {'promp_lstm': {'episodes': 3,
                                                    'final_error_m': {'mean': 0.0042}}}}}
    (folder / 'evaluation_earlier_people.json').write_text(json.dumps(earlier))
    goal = next(line for line in results_markdown(folder).splitlines()
                if 'not worse than before' in line)
    assert 'same people (pepper 0.005 m)' in goal and 'pepper 0.0042 m' in goal
    assert goal.endswith('| met |')
    earlier['robots']['pepper']['promp_lstm']['final_error_m']['mean'] = 0.0051
    (folder / 'evaluation_earlier_people.json').write_text(json.dumps(earlier))
    assert next(line for line in results_markdown(folder).splitlines()
                if 'not worse than before' in line).endswith('**not met** |')
