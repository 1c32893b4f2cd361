"""Promises of msg_docs/ about the sim node, each held to over real DDS."""
import json
import math
import re

import pytest
import rclpy
from conftest import REPO, needs_corpus
from geometry_msgs.msg import Pose2D
from helpers import tf2
from helpers.processes import SIM, sim_process
from rclpy.context import Context
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSPolicyKind, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from law_nav_sim.client import SimClient, connect

EVERY = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL)
INFRASTRUCTURE = ('/rosout', '/parameter_events')


def documented():
    """The sim's topic and service names, from the table in msg_docs/README.md."""
    index = (REPO / 'msg_docs' / 'README.md').read_text()
    return set(re.findall(r'^\| `(/\w+)` \| [^|]+ \| `[\w/]+`', index, re.M))


def test_a_namespace_moves_every_topic_and_service():
    with sim_process(command=SIM + ['--ros-args', '-r', '__ns:=/robot1'], env=tf2.env()):   # with /tf
        context = Context()
        rclpy.init(context=context)
        try:
            c = SimClient('law_nav_ns', context=context, namespace='/robot1')
            c.wait_ready()

            def names():
                if ('sim', '/robot1') not in c.get_node_names_and_namespaces():
                    return set()   # endpoints can be matched before the graph knows the node
                graph = (c.get_publisher_names_and_types_by_node('sim', '/robot1')
                         + c.get_subscriber_names_and_types_by_node('sim', '/robot1')
                         + c.get_service_names_and_types_by_node('sim', '/robot1'))
                return {name for name, _ in graph if not name.startswith(INFRASTRUCTURE)}

            moved = {'/robot1' + name for name in documented()}
            c.spin_until(lambda: moved <= names(), 'the namespaced endpoints')
            assert {n for n in names() if not n.startswith('/robot1/sim/')} == moved   # and no others
            assert all(n.startswith('/robot1/') for n in names())
            assert c.act('forward')['pose'] == {'x': 1, 'y': 0, 'heading': 90}
            [result] = c.set_parameters(start=[3, 2, 270])       # /robot1/sim's parameters
            assert result.successful and c.reset().success
            assert c.observation['pose'] == {'x': 3, 'y': 2, 'heading': 270}
            assert c.count_publishers('/observation') == 0 and c.count_subscribers('/action') == 0
            c.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)


@pytest.fixture(scope='module')
def sim(module_domain):
    with sim_process() as process, connect('law_nav_promises') as c:
        c.process = process
        yield c


@pytest.fixture
def demo(sim):
    assert [r.successful for r in sim.set_parameters(world='demo', start=[0, 0, 90])] == [True, True]
    assert sim.reset().success
    return sim


def record(c, topic, kind=String, parse=json.loads):
    """Collect every message on ``topic`` from now on (the latched one first)."""
    seen = []
    c.create_subscription(kind, topic, lambda m: seen.append(parse(m) if parse else m), EVERY)
    return seen


BURST = ['forward', 'right', 'forward', 'left', 'left', 'forward', 'right', 'right', 'forward',
         'jump', 'left'] * 5     # 55 messages, one rejected in each 11


def test_a_burst_gets_one_observation_per_message_in_arrival_order(demo):
    first = demo.observation
    observations = record(demo, 'observation', parse=lambda m: json.loads(m.data))
    demo.spin_until(lambda: observations, 'the latched observation')
    for action in BURST:              # no waiting between them
        demo.action_pub.publish(String(data=action))
    last = first['seq'] + len(BURST)
    demo.spin_until(lambda: observations[-1]['seq'] == last, f'observation {last}')
    # one burst of 11, by hand: (0,0,90) f (1,0,90) r (1,0,180) f (1,1,180) l (1,1,90) l (1,1,0)
    # f (1,0,0) r (1,0,90) r (1,0,180) f (1,1,180) jump l (1,1,90); then the same from there:
    # f (2,1,90) r (2,1,180) f blocked l (2,1,90) l (2,1,0) f blocked r r (2,1,180) f blocked ...
    final = observations[-1]
    assert (final['step'], final['last_action'], final['episode']) == (50, 'left', first['episode'])
    assert final['pose'] == {'x': 2, 'y': 1, 'heading': 90}
    got = [o for o in observations if o['seq'] > first['seq']]
    assert [o['seq'] for o in got] == sorted({o['seq'] for o in got})   # in order, none twice
    for o in got:                     # whatever a depth-1 latched topic let through is in place
        sent = BURST[o['seq'] - first['seq'] - 1]
        assert o['last_action'] == (None if sent == 'jump' else sent), o['seq']
        assert o['result'] == 'rejected' if sent == 'jump' else o['result'] in ('ok', 'blocked')


def test_a_reset_mid_episode_ends_it_without_an_episode_end(demo):
    ends = record(demo, 'episode_end', parse=lambda m: json.loads(m.data))
    running = demo.act('forward')
    assert demo.reset().success
    after = demo.observation
    assert (after['episode'], after['result'], after['seq']) == (running['episode'] + 1, 'reset',
                                                                 running['seq'] + 1)
    demo.act('stop')
    demo.spin_until(lambda: any(e['episode'] == after['episode'] for e in ends), 'its /episode_end')
    # this subscription's own copy (the latched one of an earlier episode may come first)
    assert [e['episode'] for e in ends if e['episode'] >= running['episode']] == [after['episode']]


@needs_corpus
def test_a_refused_reset_publishes_nothing(demo):
    ends = record(demo, 'episode_end', parse=lambda m: json.loads(m.data))
    poses = record(demo, 'pose', Pose2D, parse=None)
    before = demo.act('forward')
    demo.spin_until(lambda: poses and (poses[-1].x, poses[-1].y) == (1.0, 0.0), 'the pose at (1, 0)')
    count = len(poses)
    assert demo.set_parameters(world='grid')[0].successful    # start [0, 0, 90] is not on grid
    response = demo.reset()
    assert not response.success
    assert demo.set_parameters(world='demo')[0].successful
    nxt = demo.act('left')           # the very next observation, pose and nothing in between
    assert (nxt['seq'], nxt['episode'], nxt['step']) == (before['seq'] + 1, before['episode'],
                                                         before['step'] + 1)
    demo.spin_until(lambda: len(poses) > count, 'the pose of the left turn')
    assert [(p.x, p.y, p.theta) for p in poses[count:]] == [(1.0, 0.0, 0.0)]
    assert not [e for e in ends if e['episode'] >= before['episode']]


def atomically(c, **values):
    future = c.parameters.set_parameters_atomically([Parameter(k, value=v) for k, v in values.items()])
    return c.call(future, 'set_parameters_atomically').result


def current(c):
    future = c.parameters.get_parameters(['world', 'start'])
    world, start = c.call(future, 'get_parameters').values
    return world.string_value, list(start.integer_array_value)


@needs_corpus
def test_world_and_start_in_one_atomic_call(demo):
    [one_by_one] = demo.set_parameters(start=[3, 5, 180])    # not a node of demo
    assert not one_by_one.successful
    assert atomically(demo, world='grid', start=[3, 5, 180]).successful
    assert current(demo) == ('grid', [3, 5, 180])
    assert demo.reset().success and demo.observation['pose'] == {'x': 3, 'y': 5, 'heading': 180}
    refused = atomically(demo, world='demo', start=[3, 5, 180])   # the start does not fit demo
    assert not refused.successful and 'not a node' in refused.reason
    assert current(demo) == ('grid', [3, 5, 180])            # neither of the two changed


def test_pose_comes_with_every_observation_with_theta_in_0_2pi(demo):
    poses = record(demo, 'pose', Pose2D, parse=None)
    demo.spin_until(lambda: poses, 'the latched pose')
    poses.clear()
    seen = []
    for action in ['left', 'left', 'left', 'left', 'left', 'forward', 'right', 'jump', 'stop']:
        obs = demo.act(action)
        demo.spin_until(lambda: len(poses) == len(seen) + 1, f'the pose after {action}')
        seen.append(obs)
    # headings by hand: 90 -left-> 0, 270, 180, 90, 0; forward blocked (north wall); right 90
    assert [o['pose']['heading'] for o in seen] == [0, 270, 180, 90, 0, 0, 90, 90, 90]
    for pose, obs in zip(poses, seen):
        assert (pose.x, pose.y) == (obs['pose']['x'], obs['pose']['y'])
        assert 0 <= pose.theta < 2 * math.pi
        assert pose.theta == pytest.approx(math.radians(obs['pose']['heading']))
    assert [round(p.theta, 6) for p in poses[:4]] == [0.0, round(1.5 * math.pi, 6), round(math.pi, 6),
                                                      round(0.5 * math.pi, 6)]


def test_episode_end_arrives_before_the_stopped_observation(demo):
    order = []
    demo.create_subscription(String, 'episode_end',
                             lambda m: order.append(('end', json.loads(m.data)['episode'])), EVERY)
    demo.create_subscription(String, 'observation', lambda m: order.append(
        ('stopped', json.loads(m.data)['episode'])) if '"stopped"' in m.data else None, EVERY)
    for _ in range(10):
        episode = demo.act('right')['episode']
        demo.act('stop')
        both = [('end', episode), ('stopped', episode)]
        demo.spin_until(lambda e=both: all(x in order for x in e), 'the end of the episode')
        assert [entry for entry in order if entry[1] == episode] == both


def test_a_best_effort_action_publisher_does_not_match(demo):
    """msg_docs/action.md: the sim's reliable /action subscription refuses it, so what it publishes
    never arrives; the next action of a reliable publisher is the one the sim answers."""
    refused = []
    best_effort = demo.create_publisher(
        String, 'action', QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
        event_callbacks=PublisherEventCallbacks(incompatible_qos=refused.append))
    demo.spin_until(lambda: refused, 'the incompatible QoS event of the best-effort publisher')
    assert QoSPolicyKind(refused[-1].last_policy_kind) == QoSPolicyKind.RELIABILITY
    assert (best_effort.get_subscription_count(), demo.action_pub.get_subscription_count()) == (0, 1)
    before = demo.observation
    best_effort.publish(String(data='forward'))
    after = demo.act('left')
    assert (after['seq'], after['last_action'], after['pose']) == \
        (before['seq'] + 1, 'left', {'x': 0, 'y': 0, 'heading': 0})
    demo.destroy_publisher(best_effort)
