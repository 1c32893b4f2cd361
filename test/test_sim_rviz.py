"""The sim's RViz topics over real DDS: map markers, robot pose, episode path, diagnostics."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from helpers.processes import sim_process
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker, MarkerArray

from law_nav_sim import rviz
from law_nav_sim.client import connect
from law_nav_sim.interface import DEFAULT_START, DIAGNOSTICS_QOS, LATCHED, profile
from law_nav_sim.world import load_world


class Topics:
    """The latest /map_markers, /robot_pose and /path, and every /diagnostics, of one client."""

    def __init__(self, client):
        self.client, self.markers, self.pose, self.path, self.diagnostics = client, None, None, None, []
        client.create_subscription(MarkerArray, 'map_markers', lambda m: setattr(self, 'markers', m),
                                   profile(LATCHED))
        client.create_subscription(PoseStamped, 'robot_pose', lambda m: setattr(self, 'pose', m),
                                   profile(LATCHED))
        client.create_subscription(Path, 'path', lambda m: setattr(self, 'path', m), profile(LATCHED))
        client.create_subscription(DiagnosticArray, 'diagnostics', self.diagnostics.append,
                                   profile(DIAGNOSTICS_QOS))

    def act(self, action, length):
        """Act; wait until /robot_pose shows the answer's pose and /path has ``length`` poses."""
        observation = self.client.act(action)
        self.client.spin_until(lambda: self.pose is not None and self.path is not None and
                               pose_of(self.pose) == observation['pose'] and
                               len(self.path.poses) == length, f'/robot_pose and /path after {action}')
        return observation


def pose_of(msg):
    """The SAIL pose dict of a PoseStamped in frame map."""
    q = msg.pose.orientation
    yaw = 2 * math.atan2(q.z, q.w)
    heading = round(math.degrees(math.pi / 2 - yaw)) % 360
    return {'x': round(msg.pose.position.x), 'y': round(-msg.pose.position.y), 'heading': heading}


def cell(p):
    return (round(p.x), round(-p.y))


@pytest.fixture(scope='module')
def topics():
    with sim_process(), connect('law_nav_rviz') as c:
        yield Topics(c)


def test_map_markers_show_the_world(topics):
    topics.client.spin_until(lambda: topics.markers is not None, '/map_markers')
    world, markers = load_world('demo'), topics.markers.markers
    assert markers[0].action == Marker.DELETEALL
    assert {m.header.frame_id for m in markers} == {'map'}
    halls = {m.ns.split('/')[1]: m for m in markers if m.ns.startswith('halls/')}
    floors = {}
    for pair, hall in world.halls.items():
        floors.setdefault(hall.floor, set()).add(frozenset(pair))
    assert set(halls) == set(floors)
    for floor, m in halls.items():
        assert m.type == Marker.LINE_LIST and len(m.points) == 2 * len(floors[floor])
        segments = {frozenset((cell(a), cell(b))) for a, b in zip(m.points[::2], m.points[1::2])}
        assert segments == floors[floor]
        assert (m.color.r, m.color.g, m.color.b) == pytest.approx(rviz.FLOOR_COLOURS[floor])
    assert len({(m.color.r, m.color.g, m.color.b) for m in halls.values()}) == len(halls)
    walls = {m.ns.split('/')[1]: m for m in markers if m.ns.startswith('walls/')}
    assert set(walls) == {h.wall for h in world.halls.values()}
    for wall, m in walls.items():
        assert len(m.points) == 2 * sum(h.wall == wall for h in world.halls.values())
    labels = {(cell(m.pose.position), m.text) for m in markers if m.ns == 'item_labels'}
    assert labels == {(c, item) for c, item in world.items.items() if item}
    [nodes] = [m for m in markers if m.ns == 'nodes']
    assert {cell(p) for p in nodes.points} == set(world.items)


def test_robot_pose_and_a_path_that_grows_by_one_pose_per_move(topics):
    c = topics.client
    assert c.set_parameters(world='demo', start=DEFAULT_START)[0].successful
    assert c.reset().success
    c.spin_until(lambda: topics.path is not None and len(topics.path.poses) == 1, 'path of the reset')
    assert pose_of(topics.path.poses[0]) == {'x': 0, 'y': 0, 'heading': 90}
    poses = [{'x': 0, 'y': 0, 'heading': 90}]
    for action, moves in (('forward', 1), ('right', 1), ('forward', 1), ('forward', 1), ('forward', 1),
                          ('left', 1), ('jump', 0)):
        observation = topics.act(action, len(poses) + moves)
        if moves:
            poses.append(observation['pose'])
        assert topics.pose.header.frame_id == topics.path.header.frame_id == 'map'
        assert pose_of(topics.pose) == observation['pose']
        assert [pose_of(p) for p in topics.path.poses] == poses
    assert poses[4:6] == [{'x': 1, 'y': 2, 'heading': 180}] * 2   # a blocked forward is a move too
    assert topics.act('stop', len(poses))['result'] == 'stopped'
    assert [pose_of(p) for p in topics.path.poses] == poses   # it stays until the next move
    topics.act('right', 2)
    assert [pose_of(p) for p in topics.path.poses] == [poses[-1], {'x': 1, 'y': 2, 'heading': 180}]
    assert c.reset().success
    c.spin_until(lambda: len(topics.path.poses) == 1, 'the path cleared by /reset')
    assert pose_of(topics.path.poses[0]) == pose_of(topics.pose) == {'x': 0, 'y': 0, 'heading': 90}


def test_diagnostics_once_a_second(topics):
    c = topics.client
    seen = len(topics.diagnostics)
    c.spin_until(lambda: len(topics.diagnostics) >= seen + 2, 'two /diagnostics', 10)
    [status] = topics.diagnostics[-1].status
    values = {kv.key: kv.value for kv in status.values}
    assert (status.name, status.level, status.hardware_id) == ('sim', DiagnosticStatus.OK, 'law_nav')
    assert values['world'] == 'demo' and int(values['action_publishers']) >= 1
    assert int(values['observations']) == c.observation['seq']
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec / 1e9 for m in topics.diagnostics[-2:]]
    assert 0.5 < stamps[1] - stamps[0] < 1.5
