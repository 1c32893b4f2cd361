"""The planner over real DDS with the hand-set reader model (helpers.models.save_reader), whose
actions depend on the words: how an input is parsed shows in what the planner does.

Every case starts at the demo start (0, 0, 90), halls ahead: "go forward" (any share of go/forward
words over 1/3) walks three halls to the wall at (3, 0); a sentence without such words stops at
once. Worked out by hand in test_hand_model.py.
"""
import argparse
import signal
import subprocess

import pytest
import torch
from conftest import REPO
from helpers import graph
from helpers.models import reader
from helpers.processes import sim_process
from std_msgs.msg import String

START = {'x': 0, 'y': 0, 'heading': 90}


@pytest.fixture(scope='module')
def reading(module_domain):
    """One sim and one reader planner for this module's cases."""
    with graph.running(reader(), graph.PATIENT) as (sim, planner, c):
        yield sim, planner, c


# name: (data, the outcome's text, its sentences, its actions from the demo start; None: rejected)
CASES = {
    'plain text': ('go forward', 'go forward', 1, graph.WALK),
    'two sentences': ('go forward. go forward', 'go forward. go forward', 2, graph.WALK),
    'no known words': ('florp the zibble quux', 'florp the zibble quux', 1, []),
    'one go in four words': ('walk to the lamp', 'walk to the lamp', 1, []),
    'control characters': ('go\x07 \x1b[2Jforward\x7f\r\n\x08', 'go\x07  forward\x7f\r\n\x08',
                           1, graph.WALK),   # the terminal code goes, the other controls stay
    'JSON text': ('{"id": "j1", "text": "go forward"}', 'go forward', 1, graph.WALK),
    'JSON sentences': ('{"id": "j2", "sentences": ["florp", "go forward"]}', 'florp\ngo forward', 2,
                       graph.WALK),
    # split at '.', "go" alone would walk; read as one sentence, 2 go words in 7 do not
    'JSON sentences are not split again': (
        '{"id": "j3", "sentences": ["go. forward florp florp florp florp florp"]}',
        'go. forward florp florp florp florp florp', 1, []),
    'JSON that is not an object': ('["go", "forward"]', '["go", "forward"]', 0, None),   # rejected
    'NUL (rclpy ends the string there)': ('go\x00 zibble zibble zibble', 'go', 1, graph.WALK),
    'Mandarin': ('向前走到台灯', '向前走到台灯', 1, []),
}


@pytest.mark.parametrize('name', CASES)
def test_what_the_planner_reads_decides_what_it_does(reading, name):
    _, planner, c = reading
    data, text, sentences, actions = CASES[name]
    seq = c.reset_to([0, 0, 90])
    before = len(c.outcomes)
    if data.startswith('{'):
        data = data[:-1] + f', "min_seq": {seq}}}'
        c.instruction_pub.publish(String(data=data))
    else:
        c.instruct('turn right', graph.TIMEOUT, min_seq=seq)   # at the start a hall is ahead: stops at once
        before = len(c.outcomes)
        c.instruction_pub.publish(String(data=data))
    c.spin_until(lambda: len(c.outcomes) > before, f'outcome for {name}', graph.TIMEOUT)
    [out] = list(c.outcomes.values())[before:]
    if actions is None:
        assert (out['status'], out['text'], out['sentences'], out['poses']) == ('rejected', text, 0, [])
        return
    assert (out['status'], out['text'], out['sentences'], out['actions']) == \
        ('stopped', text, sentences, actions), out
    assert out['poses'][0] == START and out['final_pose'] == (graph.AT_WALL if actions else START)
    assert planner.proc.poll() is None


def test_invalid_utf8_is_read_with_replacement_characters(reading):
    _, _, c = reading
    seq = c.reset_to([0, 0, 90])
    c.instruct('turn right', graph.TIMEOUT, min_seq=seq)
    before = len(c.outcomes)
    c.instruction_pub.publish(graph.cdr_string(b'go \xff\xfe forward \xc3'))
    c.spin_until(lambda: len(c.outcomes) > before, 'outcome', graph.TIMEOUT)
    [out] = list(c.outcomes.values())[before:]
    assert (out['status'], out['actions']) == ('stopped', graph.WALK)
    assert out['text'] == 'go \ufffd\ufffd forward \ufffd'


def test_an_over_long_instruction_is_rejected_with_its_first_200_characters(reading):
    _, _, c = reading
    text = 'go forward ' * 1000
    out = c.instruct(text, graph.TIMEOUT)
    assert out['status'] == 'rejected' and out['actions'] == []
    assert out['text'] == text[:200] + '... (11000 characters)'
    assert out['reason'] == 'instruction too long: 11000 characters (max_chars 10000)'


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM'])
def test_a_planner_shut_down_mid_run_publishes_no_outcome(sig):
    with graph.running(reader(), graph.PATIENT) as (sim, planner, c):
        # warm_up: the planner has matched the sim before it is paused
        with graph.waiting_on_a(c, sim, graph.warm_up(c)):
            assert planner.interrupt(getattr(signal, sig)) == 0, planner.output()[-3000:]
        c.spin_until(lambda: 'planner' not in c.get_node_names(), 'the planner gone from the graph',
                     graph.TIMEOUT)
        assert 'A' not in c.outcomes and c.actions[-1:] == ['forward']
        log = planner.output()
    assert 'Traceback' not in log and 'instruction A: preempted' not in log
    assert not [line for line in log.splitlines() if 'instruction A: ' in line and "'" not in line]


def test_max_steps_in_a_non_final_sentence_over_dds():
    with graph.running(reader(), 'max_steps:=2', graph.PATIENT) as (_, _, c):
        assert c.instruct('turn right', graph.TIMEOUT)['status'] == 'stopped'   # the graph has matched
        seq = c.reset_to([0, 0, 90])
        # by hand (test_hand_model): "go forward" is cut after 2 halls at (2, 0); "turn right" with
        # a hall ahead stops at once; the last "go forward" takes the hall left to the wall, stops
        out = c.instruct('go forward. turn right. go forward', graph.TIMEOUT, ident='cut', min_seq=seq)
        assert (out['status'], out['actions'], out['final_pose']) == ('max_steps', graph.WALK, graph.AT_WALL)
        assert out['reason'] == 'sentence 1 of 3 reached max_steps (2) without stopping'
        c.spin_until(lambda: c.observation['seq'] >= out['final_seq'], 'the last observation', graph.TIMEOUT)
        assert (c.observation['seq'], c.observation['result']) == (out['final_seq'], 'stopped')
        ended = c.episode_end(c.observation['episode'])
        assert ended['actions'] == graph.WALK + ['stop']             # the last sentence stopped: stop sent
        seq = c.reset_to([0, 0, 90])
        out = c.instruct('turn right. go forward', graph.TIMEOUT, ident='capped', min_seq=seq)
        assert (out['status'], out['actions']) == ('max_steps', ['forward'] * 2)
        assert out['reason'] == 'sentence 2 of 2 reached max_steps (2) without stopping'
        after = c.act('left')   # no stop came first: the episode goes on, step 3
        assert (after['seq'], after['step'], after['result']) == (out['final_seq'] + 1, 3, 'ok')


def test_after_a_timeout_the_next_instruction_starts_from_the_next_reset():
    with graph.planner_process(reader(), 'observation_timeout:=3.0'), graph.client(sim=False) as c:
        with graph.frozen_sim(c):     # A's go forward is never answered
            out = c.outcome('A')
            assert (out['status'], out['actions']) == ('timeout', [])
            assert out['reason'].startswith("no observation answered action 'forward'")
        with sim_process('start:=[3,2,270]'):
            graph.only_one_sim(c)
            for attempt in range(int(graph.TIMEOUT / 3)):   # on a loaded machine the planner may find the
                out = c.instruct('go forward', graph.TIMEOUT, ident=f'B{attempt}')   # new sim after 3 s
                if out['status'] != 'timeout':
                    break
                assert out['reason'].startswith('no observation') and out['actions'] == [], out
        assert out['poses'][:1] == [{'x': 3, 'y': 2, 'heading': 270}], out   # the new sim's reset
        assert (out['status'], out['actions'], out['final_pose']) == \
            ('stopped', ['forward'] * 3, {'x': 0, 'y': 2, 'heading': 270})


BAD_MODELS = {
    'truncated': lambda path: path.write_bytes((reader() / 'member-00.pt').read_bytes()[:3000]),
    'random bytes': lambda path: path.write_bytes(bytes(range(256)) * 40),
    'another tensor file': lambda path: torch.save({'weights': torch.zeros(3)}, path),
    'a pickle of another kind': lambda path: torch.save(argparse.Namespace(layers=3), path),
}


@pytest.mark.parametrize('kind', BAD_MODELS)
def test_a_bad_model_file_makes_the_planner_exit_1_with_a_clear_message(tmp_path, kind):
    folder = tmp_path / 'model'
    folder.mkdir()
    BAD_MODELS[kind](folder / 'member-00.pt')
    done = subprocess.run(graph.PLANNER + ['--ros-args', '-p', f'model:={folder}'], capture_output=True,
                          text=True, timeout=120, cwd=REPO)
    assert done.returncode == 1, done.stderr
    [line] = done.stderr.splitlines()   # one line, without torch's advice to load it unsafely
    assert 'weights_only' not in line
    assert line.startswith(f'planner: {folder / "member-00.pt"}: not a law_nav model file')
    assert 'Traceback' not in done.stderr + done.stdout
