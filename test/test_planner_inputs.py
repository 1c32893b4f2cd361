"""Bad input and the queue over real DDS: one sim and one walker planner for the whole module."""
import json

import pytest
from helpers import graph
from helpers.models import walker
from helpers.processes import sim_process
from std_msgs.msg import String

from law_nav.ros.planner_client import PlannerClient
from law_nav_sim.episode import observation_problem
from law_nav_sim.interface import LATCHED, profile


@pytest.fixture(scope='module')
def queueing(module_domain):
    """One sim and one walker planner (queue policy, queue of 1) for this module's simple cases."""
    with graph.running(walker(), 'queue_size:=1', graph.PATIENT) as (sim, planner, c):
        # where each case starts
        assert c.instruct('go forward', graph.TIMEOUT)['final_pose'] == graph.AT_WALL
        yield sim, planner, c


BAD = {
    'empty': ('', 'rejected', 'no words'),
    'whitespace': (' \t\n \r\n ', 'rejected', 'no words'),
    'punctuation only': ('... ?! ;', 'rejected', 'no words'),
    'emoji only': ('🚶 ➡️ 🛋️', 'rejected', 'no words'),
    '100 KB': ('go forward ' * 9310, 'rejected', 'too long: 102410 characters'),
    'unknown words': ('florp the zibble quux', 'stopped', "3 words unknown to the model: 'florp'"),
    'Mandarin': ('向前走到台灯', 'stopped', "1 word unknown to the model: '向前走到台灯'; most words are "
                 'unknown: the model expects English instructions (lang en)'),
    'control characters': ('go\x07 \x1b[2Jforward\x7f\r\n\x08', 'stopped', '0 actions (1 sentence)'),
    'terminal colours': ('\x1b[1;32mgo\x1b[0m forward\x1b[K', 'stopped', '0 actions (1 sentence)'),
    'JSON without text': ('{"id": "j", "text": 5}', 'rejected', 'needs "text"'),
    'JSON missing its brace': ('{"id": "bad-json", "text": "go forward"', 'rejected',
                               "not valid JSON (Expecting ',' delimiter: line 1 column 40"),
    'JSON that is not an object': ('[1, 2]', 'rejected', 'must be an object, not a list'),
    'NUL (rclpy ends the string there)': ('go\x00 forward', 'stopped', 'stopped after 0 actions'),
    'invalid UTF-8': (graph.cdr_string(b'go \xff\xfe forward \xc3'), 'stopped', 'stopped after 0 actions'),
}


TEXT = {   # what the planner read, where it differs from what was sent
    'NUL (rclpy ends the string there)': 'go',
    'invalid UTF-8': 'go \ufffd\ufffd forward \ufffd',
    '100 KB': 'go forward ' * 18 + 'go... (102410 characters)',
    'control characters': 'go\x07  forward\x7f\r\n\x08',   # the terminal code removed
    'terminal colours': ' go  forward ',
}


@pytest.mark.parametrize('name', BAD)
def test_bad_input_gets_one_outcome_and_the_node_goes_on(queueing, name):
    _, planner, c = queueing
    data, status, why = BAD[name]
    before = len(c.outcomes)
    c.instruction_pub.publish(data if isinstance(data, bytes) else String(data=data))
    c.spin_until(lambda: len(c.outcomes) > before, f'outcome for {name}', graph.TIMEOUT)
    [out] = list(c.outcomes.values())[before:]
    assert out['status'] == status and why in out['reason'], out
    assert ('unknown' in out['reason']) == ('unknown' in why), out
    assert len(json.dumps(out)) < 2000
    assert out['text'] == TEXT.get(name, data)
    if status == 'stopped':   # the walker, at the wall, stops at once
        assert (out['actions'], out['poses']) == ([], [graph.AT_WALL])
    follow_up = c.instruct('go forward', graph.TIMEOUT, min_seq=c.reset_to([0, 0, 90]))
    assert (follow_up['status'], follow_up['actions']) == ('stopped', graph.WALK)
    assert planner.proc.poll() is None


def test_queue_policy_queues_one_and_rejects_the_overflow(queueing):
    sim, _, c = queueing
    with graph.waiting_on_a(c, sim, c.reset_to([0, 0, 90])):
        c.send('walk to the lamp', 'B')
        c.send('turn left', 'C')
        c.spin_until(lambda: 'C' in c.outcomes, 'outcome of C', graph.TIMEOUT)
        assert c.outcomes['C']['status'] == 'rejected'
        assert 'queue full: 1 instruction waiting (queue_size 1)' in c.outcomes['C']['reason']
        assert 'A' not in c.outcomes and 'B' not in c.outcomes   # A waits for the paused sim
    a, b = c.outcome('A'), c.outcome('B')
    assert (a['status'], a['actions'], a['final_pose']) == ('stopped', graph.WALK, graph.AT_WALL)
    assert (b['status'], b['actions'], b['poses']) == ('stopped', [], [graph.AT_WALL])   # at the wall
    assert list(c.outcomes)[-3:] == ['C', 'A', 'B']


class Tolerant(PlannerClient):
    """A client that passes over what is not an observation on /observation instead of failing on it."""

    def _on_observation(self, msg):
        try:
            observation = json.loads(msg.data)
        except ValueError:
            return
        if not observation_problem(observation):
            self.observation = observation


def test_an_observation_that_is_not_one_is_logged_and_ignored():
    """Each is logged; the next instruction runs from the sim's true state (none of them is taken
    for the latest observation, not even one with a seq far ahead)."""
    with sim_process(), graph.planner_process(walker()) as planner, graph.client(cls=Tolerant) as c:
        seq = graph.warm_up(c)
        ahead = {**c.observation, 'seq': seq + 1000, 'pose': {'x': 9, 'y': 9, 'heading': 45}}
        bad = {'not JSON': "ignored an /observation that is not JSON: 'not JSON'",
               '[1, 2]': 'ignored a malformed /observation: an observation must be a JSON object, not list',
               '{"seq": 7, "episode": 1}': 'ignored a malformed /observation: "step" must be an integer',
               json.dumps(ahead): 'ignored a malformed /observation: "pose" must be {"x", "y", "heading"}'}
        garbage = c.create_publisher(String, 'observation', profile(LATCHED))
        c.spin_until(lambda: garbage.get_subscription_count() == 2, "the planner's /observation and ours",
                     graph.TIMEOUT)
        for data, logged in bad.items():
            garbage.publish(String(data=data))
            c.spin_until(lambda line=logged: line in planner.output(), f'the log {logged!r}', graph.TIMEOUT)
        out = c.instruct('go forward', graph.TIMEOUT, min_seq=seq)
    assert (out['status'], out['actions'], out['final_pose']) == ('stopped', graph.WALK, graph.AT_WALL)
    assert out['poses'][0] == {'x': 0, 'y': 0, 'heading': 90}
