"""Bad inputs get one clear message before anything starts, and paths resolve from anywhere."""
import fractions
import os
import re
import subprocess
import sys

import pytest
import torch
from conftest import REPO, needs_corpus
from helpers.processes import LAW_NAV
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from law_nav import bag
from law_nav.checkpoint import load_member, load_policy
from law_nav.model_files import ModelError, model_folder, package_folders


def law_nav(*args, cwd=REPO):
    """Run ``law-nav`` in ``cwd`` on this checkout's code (also from another directory)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO),
                                                                   os.environ.get('PYTHONPATH')])))
    return subprocess.run(LAW_NAV + list(args), capture_output=True, text=True, timeout=300, cwd=cwd,
                          env=env)


def message(path):
    try:
        load_member(path)
    except ModelError as e:
        return str(e)
    raise AssertionError(f'{path} loaded')


def test_a_missing_model_folder_says_so(tmp_path):
    for folder in (tmp_path / 'nowhere', 'models/nowhere'):
        try:
            load_policy(folder)
        except ModelError as e:
            assert str(e) == f'model folder {folder} does not exist'
        else:
            raise AssertionError('loaded')


def test_a_corrupt_or_foreign_checkpoint_is_not_a_law_nav_model_and_no_torch_advice(tmp_path):
    torch.save(fractions.Fraction(1, 2), tmp_path / 'pickle.pt')
    (tmp_path / 'bytes.pt').write_bytes(b'\x80\x04 not a model' * 10)
    (tmp_path / 'half.pt').write_bytes((REPO / 'models' / 'default' / 'member-00.pt').read_bytes()[:5000])
    for name in ('pickle.pt', 'bytes.pt', 'half.pt'):
        text = message(tmp_path / name)
        assert text.startswith(f'{tmp_path / name}: not a law_nav model file (')
        assert 'weights_only' not in text and 'trust' not in text and '\n' not in text
        assert len(text) < 200 + len(str(tmp_path))


def test_shipped_models_are_found_from_any_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    found = model_folder('models/default')
    assert found.is_dir() and found.parent.parent in package_folders()
    assert load_policy('models/default').model.members >= 1
    done = law_nav('evaluate', '--models', 'models/nowhere', '--limit', '1', '--json', cwd=tmp_path)
    assert done.returncode == 1 and 'model folder models/nowhere does not exist' in done.stderr


def test_record_checks_its_models_before_starting_anything(tmp_path):
    done = law_nav('record', '--models', str(tmp_path / 'nowhere'), '--bag', str(tmp_path / 'bag'))
    assert done.returncode == 1
    assert done.stderr == f'law-nav record: model folder {tmp_path / "nowhere"} does not exist\n'
    assert not (tmp_path / 'bag').exists() and '--resume' not in done.stderr + done.stdout


def test_record_reads_a_corrupt_model_in_a_child_and_says_so_before_starting_anything(tmp_path):
    (tmp_path / 'models' / 'grid').mkdir(parents=True)
    (tmp_path / 'models' / 'grid' / 'member-00.pt').write_bytes(b'\x80\x04 not a model' * 10)
    done = law_nav('record', '--models', str(tmp_path / 'models'), '--map', 'grid', '--bag',
                   str(tmp_path / 'bag'))
    assert done.returncode == 1
    assert done.stderr.startswith(f'law-nav record: {tmp_path / "models" / "grid" / "member-00.pt"}: '
                                  'not a law_nav model file (')
    assert done.stderr.count('\n') == 1 and not (tmp_path / 'bag').exists()


def test_demo_and_record_run_no_model_and_never_import_torch():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO),
                                                                   os.environ.get('PYTHONPATH')])))
    for verb in ('demo', 'record'):
        done = subprocess.run([sys.executable, '-X', 'importtime', '-m', 'law_nav.cli', verb, '--help'],
                              capture_output=True, text=True, timeout=300, cwd=REPO, env=env)
        assert done.returncode == 0 and 'usage' in done.stdout
        assert 'law_nav.cli' in done.stderr   # -X importtime did list the imports
        assert not [line for line in done.stderr.splitlines() if re.search(r'\btorch\b', line)], verb


def test_score_of_a_bag_without_episodes_fails(tmp_path):
    writer = bag.BagWriter(tmp_path / 'bag')
    writer.write('/action', 1_000, serialize_message(String(data='forward')))
    writer.close()
    for json_flag in ([], ['--json']):
        done = law_nav('score', str(tmp_path / 'bag'), *json_flag)
        assert done.returncode == 1 and 'no finished episode' in done.stderr


CORPUS_COMMANDS = {   # command: arguments that would work with the corpus
    'train': ['--protocol', 'vdev', '--held-out', 'l', '--out', 'OUT'],
    'train-speaker': ['--protocol', 'vdev', '--held-out', 'l', '--out', 'OUT'],
    'augment': ['--speaker', str(REPO / 'models' / 'vdev-speaker' / 'l'), '--held-out', 'l',
                '--count', '2', '--out', 'OUT'],
    'bench-planner': ['-n', '1'],
    'bench': ['--skip-train', '--sentences', '2'],
    'soak': ['-n', '1', '--only', 'soak'],
}


@pytest.mark.parametrize('command', CORPUS_COMMANDS)
def test_a_missing_corpus_is_one_line_and_status_1(command, tmp_path):
    nowhere = tmp_path / 'nowhere'
    args = [str(tmp_path / 'out') if a == 'OUT' else a for a in CORPUS_COMMANDS[command]]
    env = dict(os.environ, LAW_NAV_DATA=str(nowhere))
    done = subprocess.run([*LAW_NAV, command, *args], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path, env=env)
    assert (done.returncode, done.stdout) == (1, '')
    assert done.stderr.startswith(f'law-nav {command}: SAIL corpus file not found: {nowhere}/'), done.stderr
    assert done.stderr.count('\n') == 1 and f"LAW_NAV_DATA is '{nowhere}'" in done.stderr


def test_augment_with_a_missing_speaker_folder_is_one_line_and_status_1(tmp_path):
    done = law_nav('augment', '--speaker', str(tmp_path / 'nowhere'), '--held-out', 'l', '--count', '2',
                   '--out', str(tmp_path / 'out.jsonl'))
    assert done.returncode == 1
    assert done.stderr == f'law-nav augment: no speaker-*.pt speaker files in {tmp_path / "nowhere"}\n'


@needs_corpus
def test_train_with_an_unreadable_synthetic_file_is_one_line_and_status_1(tmp_path):
    (tmp_path / 'bad.jsonl').write_text('not json\n')
    for name, says in (('bad.jsonl', 'bad.jsonl line 1: Expecting value'),
                       ('missing.jsonl', 'missing.jsonl: No such file or directory')):
        done = law_nav('train', '--protocol', 'vdev', '--held-out', 'l', '--limit', '5', '--epochs', '1',
                       '--synthetic', str(tmp_path / name), '--out', str(tmp_path / 'out'))
        assert done.returncode == 1 and done.stderr.count('\n') == 1, done.stderr
        assert done.stderr.startswith(f'law-nav train: --synthetic {tmp_path}/') and says in done.stderr
