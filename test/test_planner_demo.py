"""``law-nav demo`` end to end: it starts the sim and the planner, and leaves nothing behind."""
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import REPO, needs_corpus
from helpers.graph import AT_WALL, WALK
from helpers.models import mandarin_model, walker, wanderer
from helpers.processes import LAW_NAV

from law_nav.demo import DEMO_INSTRUCTION, DEMO_INSTRUCTIONS
from law_nav.ros.processes import die_with_parent

DEMO = [*LAW_NAV, 'demo']
DEFAULT_MODEL = REPO / 'models' / 'default'


def run_demo(*args, domain):
    """Run the demo on a ROS domain of its own; return the finished process."""
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    return subprocess.run(DEMO + list(args), capture_output=True, text=True, timeout=300, env=env,
                          cwd=REPO)


def commands(domain):
    """{pid: command line} of the law_nav processes still running on ``domain``."""
    found = {}
    for proc in Path('/proc').glob('[0-9]*'):
        try:
            env = (proc / 'environ').read_bytes().split(b'\0')
            cmd = (proc / 'cmdline').read_bytes()
        except OSError:
            continue
        if f'ROS_DOMAIN_ID={domain}'.encode() in env and b'law_nav' in cmd:
            found[int(proc.name)] = cmd.split(b'\0')
    return found


def leftovers(domain):
    """PIDs of law_nav processes still running on ``domain``."""
    return list(commands(domain))


def test_demo_json_walks_and_ends_with_the_outcome(domain):
    done = run_demo('--json', '--model', str(walker()), domain=domain)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    outcome = json.loads(lines[-1])
    assert (outcome['status'], outcome['actions'], outcome['final_pose']) == ('stopped', WALK, AT_WALL)
    assert outcome['final_seq'] == 5   # the reset, three forwards, the stop
    assert lines[1:3] == ['observation 1: (0, 0) facing east, reset, at the sofa',
                          f'instruction: {DEMO_INSTRUCTION}']
    assert 'action: forward -> observation 3: (2, 0) facing east, ok, at the lamp' in lines
    assert 'action: stop -> observation 5: (3, 0) facing east, stopped' in lines
    assert lines[-2].startswith('outcome: stopped: stopped after 3 actions (2 sentences)')
    assert leftovers(domain) == []


def test_demo_exits_0_when_the_planner_runs_out_of_steps_and_1_when_it_rejects(domain):
    """The wanderer never stops: 50 moves (max_steps) and status 0; an instruction without words is
    rejected: status 1."""
    done = run_demo('--json', '--model', str(wanderer()), '--decode', 'greedy', '--instruction', 'go forward',
                    domain=domain)
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout.splitlines()[-1])
    assert (outcome['status'], len(outcome['actions'])) == ('max_steps', 50)
    assert outcome['reason'].startswith('sentence 1 of 1 reached max_steps (50) without stopping')
    done = run_demo('--json', '--model', str(walker()), '--instruction', '...', domain=domain)
    assert done.returncode == 1 and json.loads(done.stdout.splitlines()[-1])['status'] == 'rejected'
    assert leftovers(domain) == []


def test_demo_with_a_missing_model_fails_cleanly(domain, tmp_path):
    done = run_demo('--model', str(tmp_path), domain=domain)
    assert (done.returncode, done.stderr) == (1, f'law-nav demo: no member-*.pt model files in {tmp_path}\n')
    assert 'starting the sim' not in done.stdout   # refused before any node starts
    assert leftovers(domain) == []


@pytest.mark.skipif(not any(DEFAULT_MODEL.glob('member-*.pt')), reason='models/default not trained yet')
def test_demo_with_the_shipped_default_model_is_the_documented_example(domain):
    done = run_demo('--json', domain=domain)
    assert done.returncode == 0, done.stderr
    outcome = json.loads(done.stdout.splitlines()[-1])
    [example] = [json.loads(b) for b in re.findall(r'```json\n(.*?)```',
                                                   (REPO / 'msg_docs' / 'outcome.md').read_text(), re.S)]
    assert outcome == example   # two sentences: to the hatrack, then to the bar stool
    assert leftovers(domain) == []


def test_demo_stops_its_children_when_terminated(domain):
    env = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
    demo = subprocess.Popen(DEMO + ['--model', str(walker())], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env, cwd=REPO, preexec_fn=die_with_parent)
    deadline = time.monotonic() + 120
    children = (b'law_nav_sim.sim_node', b'law_nav.ros.planner_node')
    while not all(any(c in cmd for cmd in commands(domain).values()) for c in children):
        assert time.monotonic() < deadline and demo.poll() is None   # the sim and the planner run
        time.sleep(0.05)
    demo.send_signal(signal.SIGTERM)
    assert demo.wait(timeout=120) == 130
    deadline = time.monotonic() + 10   # a child that got its parent-death signal may still be exiting
    while leftovers(domain) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert leftovers(domain) == []


@needs_corpus   # the tiny Mandarin model is trained on the corpus
def test_demo_follows_mandarin_with_a_mandarin_model(domain):
    model = str(mandarin_model('tiny'))
    for args, text in ((['--instruction', '左转。往前走两段'], '左转。往前走两段'),
                       ([], DEMO_INSTRUCTIONS['zh'])):   # a Mandarin model's default instruction
        done = run_demo('--json', '--model', model, *args, domain=domain)
        assert done.returncode == 0, done.stderr
        lines = done.stdout.splitlines()
        outcome = json.loads(lines[-1])
        assert f'instruction: {text}' in lines and outcome['text'] == text
        assert outcome['status'] in ('stopped', 'max_steps') and outcome['sentences'] == 2
        assert 'most words are unknown' not in outcome['reason'] and outcome['actions']
        assert leftovers(domain) == []
