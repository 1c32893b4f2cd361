"""The sim node over real DDS: a sim subprocess, driven by plain rclpy clients in this process."""
import json
import math
import time

import pytest
from conftest import CORPUS_REASON, MISSING, needs_corpus
from geometry_msgs.msg import Pose2D
from helpers.processes import sim_process
from helpers.routes import ROUTES
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from law_nav_sim.client import RESEND, connect
from law_nav_sim.interface import DEFAULT_START, LATCHED, profile
from law_nav_sim.world import DEMO_WORLD, Pose

KEEP_ALL = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


@pytest.fixture(scope='module')
def client(module_domain):
    with sim_process() as sim, connect('law_nav_test') as c:
        c.sim = sim   # for its log
        yield c


@pytest.fixture
def demo(client):
    """The client, with the sim reset to the demo world at its default start."""
    results = client.set_parameters(world='demo', start=DEFAULT_START)
    assert [r.successful for r in results] == [True, True]
    assert client.reset().success
    return client


def rejection(data):
    """The documented error of a rejected action (msg_docs/action.md): at most 40 characters quoted."""
    shown = repr(data[:40]) + (f' (first 40 of {len(data)} characters)' if len(data) > 40 else '')
    return f'unknown action {shown}: the data must be exactly one of forward, left, right, stop'


def pose_of(obs):
    return Pose(**obs['pose'])


def test_late_joiner_gets_the_current_observation_and_pose(demo):
    demo.act('forward')
    current = demo.act('right')
    with connect('law_nav_late') as late:
        assert late.observation == current
        poses = []
        late.create_subscription(Pose2D, 'pose', poses.append, profile(LATCHED))
        late.spin_until(lambda: poses, '/pose')
    assert (poses[0].x, poses[0].y) == (1.0, 0.0)
    assert poses[0].theta == pytest.approx(math.radians(180))


def test_each_action_publishes_exactly_one_observation(demo):
    """Twice round the demo world's outer halls (a route written out by hand): 36 actions."""
    _, start, steps, _ = ROUTES['demo round the outer halls back to the start']
    seqs = []
    counter = demo.create_subscription(
        String, 'observation', lambda m: seqs.append(json.loads(m.data)), KEEP_ALL)
    demo.spin_until(lambda: seqs, 'latched observation')
    assert tuple(seqs[0]['pose'].values()) == start
    for action, result, pose in steps * 2:
        before = demo.observation['seq']
        obs = demo.act(action)
        assert obs['seq'] == before + 1
        assert (obs['last_action'], obs['result'], tuple(obs['pose'].values())) == (action, result, pose)
    demo.spin_until(lambda: seqs[-1]['seq'] == obs['seq'], 'the last observation, counted')
    demo.destroy_subscription(counter)
    assert [o['seq'] for o in seqs] == list(range(seqs[0]['seq'], obs['seq'] + 1))
    assert len(seqs) == 1 + 2 * len(steps) == 37


def test_blocked_forward(demo):
    demo.act('left')   # (0, 0) facing north: a wall
    obs = demo.act('forward')
    assert (obs['result'], obs['last_action'], obs['error']) == ('blocked', 'forward', '')
    assert pose_of(obs) == Pose(0, 0, 0) and obs['view']['forward']['blocked']


@pytest.mark.parametrize('data', ['jump', '', ' forward', 'FORWARD', 'forward\n', 'x' * 1_000_000,
                                  'vorwärts', '前进 🚶'])
def test_rejected_actions_and_the_node_keeps_serving(demo, data):
    before = demo.act('forward')
    obs = demo.act(data)
    assert (obs['result'], obs['last_action'], obs['seq']) == ('rejected', None, before['seq'] + 1)
    assert obs['error'].startswith('unknown action') and len(obs['error']) < 200
    assert obs['error'] == rejection(data)   # the data quoted, at most its first 40 characters
    demo.spin_until(lambda: any(line.startswith('[WARN]') and line.endswith(f'[sim]: {obs["error"]}')
                                for line in demo.sim.output().splitlines()), 'the warning in the sim log')
    assert (obs['pose'], obs['episode'], obs['step']) == \
        (before['pose'], before['episode'], before['step'])
    after = demo.act('forward')
    assert after['result'] == 'ok' and after['pose'] == {'x': 2, 'y': 0, 'heading': 90}


def test_stop_ends_the_episode(demo):
    start = demo.observation
    for action in ('forward', 'right', 'forward', 'stop'):
        obs = demo.act(action)
    assert (obs['result'], obs['episode']) == ('stopped', start['episode'])
    summary = demo.episode_end(obs['episode'])
    assert summary == {
        'episode': start['episode'], 'world': 'demo', 'start': start['pose'],
        'path': [start['pose'], {'x': 1, 'y': 0, 'heading': 90}, {'x': 1, 'y': 0, 'heading': 180},
                 {'x': 1, 'y': 1, 'heading': 180}],
        'actions': ['forward', 'right', 'forward', 'stop'], 'final_pose': obs['pose']}
    nxt = demo.act('forward')   # the next episode starts where the last one stopped
    assert (nxt['episode'], nxt['step'], nxt['pose']) == \
        (start['episode'] + 1, 1, {'x': 1, 'y': 2, 'heading': 180})


@needs_corpus
def test_reset_with_new_parameters(demo):
    before = demo.act('forward')
    results = demo.set_parameters(world='grid', start=[3, 5, 180])
    assert [r.successful for r in results] == [True, True]
    assert demo.observation == before     # nothing happens before /reset
    response = demo.reset()
    obs = demo.observation
    assert response.success and 'grid' in response.message
    assert (obs['seq'], obs['episode'], obs['step'], obs['result'], obs['world']) == \
        (before['seq'] + 1, before['episode'] + 1, 0, 'reset', 'grid')
    assert obs['view'] == ROUTES['grid yellow hall to the concrete dead end'][3][0]   # written out by hand
    assert [r.successful for r in demo.set_parameters(world=str(DEMO_WORLD), start=[3, 2, 0])] == \
        [True, True]
    assert demo.reset().success and demo.observation['pose'] == {'x': 3, 'y': 2, 'heading': 0}


def test_bad_parameters_are_refused(demo, tmp_path):
    not_a_map = tmp_path / 'map.xml'
    not_a_map.write_text('<map><nodes><node item="sofa"/></nodes></map>')
    bad = [{'world': 'nowhere'}, {'world': ''}, {'world': str(tmp_path)},
           {'world': str(not_a_map)}, {'world': 3}, {'start': [9, 9, 0]}, {'start': [0, 0, 45]},
           {'start': [0, 0]}, {'start': [0.0, 0.0, 90.0]}, {'start': 'north'}]
    for values in bad:
        [result] = demo.set_parameters(**values)
        assert not result.successful and result.reason, values
    assert demo.reset().success
    assert demo.observation['world'] == 'demo' and demo.observation['pose'] == \
        {'x': 0, 'y': 0, 'heading': 90}
    assert demo.act('forward')['result'] == 'ok'


@needs_corpus
def test_reset_refuses_a_start_that_does_not_fit_the_world(demo):
    before = demo.observation
    assert demo.set_parameters(world='grid')[0].successful   # start [0, 0, 90] is not on grid
    response = demo.reset()
    assert not response.success and 'not a node' in response.message
    assert demo.act('forward')['episode'] == before['episode']   # the demo episode goes on
    assert demo.set_parameters(world='demo')[0].successful


@pytest.mark.parametrize('name', ROUTES)
def test_hand_written_routes_over_dds(demo, name):
    world, start, steps, views = ROUTES[name]
    if world != 'demo' and MISSING:
        pytest.skip(CORPUS_REASON)
    assert [r.successful for r in demo.set_parameters(world=world, start=list(start))] == [True, True]
    assert demo.reset().success
    seen = [demo.observation]
    for action, _, _ in steps:
        seen.append(demo.act(action))
    assert [(o['last_action'], o['result'], tuple(o['pose'].values())) for o in seen[1:]] == steps
    assert seen[0]['pose'] == {'x': start[0], 'y': start[1], 'heading': start[2]}
    assert {i: seen[i]['view'] for i in views} == views
    assert [o['seq'] for o in seen] == list(range(seen[0]['seq'], seen[0]['seq'] + len(steps) + 1))


def test_a_request_lost_before_its_server_matched_is_sent_again(client):
    """A request published while no server has matched it is lost (as to a sim just restarted whose
    killed predecessor still looks ready): call_resending sends it again until one is answered."""
    name = 'law_nav_test_late_server'
    caller = client.create_client(Trigger, name)
    sent = []

    def send():
        sent.append(time.monotonic())
        if len(sent) == 2:   # the server appears only after the first request went nowhere
            client.create_service(Trigger, name, lambda request, response: Trigger.Response(
                success=True, message=f'request {len(sent)}'))
        return caller.call_async(Trigger.Request())

    response = client.call_resending(send, f'{name} response', RESEND * 6)
    assert response.success and len(sent) >= 2
    assert sent[1] - sent[0] == pytest.approx(RESEND, abs=1.0)
    with pytest.raises(TimeoutError, match=r'no lost response within 1\.0 s \(1 requests sent\)'):
        client.call_resending(lambda: client.create_client(Trigger, 'nobody').call_async(
            Trigger.Request()), 'lost response', 1.0)

