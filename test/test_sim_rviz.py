"""The sim's RViz topics over real DDS: map markers, robot pose, episode path, diagnostics."""
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from helpers.processes import sim_process
from nav_msgs.msg import Path
from visualization_msgs.msg import Marker, MarkerArray

from law_nav_sim.client import connect
from law_nav_sim.interface import DEFAULT_START, DIAGNOSTICS_QOS, LATCHED, profile


class Topics:
    """The latest /map_markers, /robot_pose and /path, and every /diagnostics, of one client."""

    def __init__(self, client):
        self.client, self.pose, self.path, self.diagnostics, self.all_markers = client, None, None, [], []
        client.create_subscription(MarkerArray, 'map_markers', self.all_markers.append, profile(LATCHED))
        client.create_subscription(PoseStamped, 'robot_pose', lambda m: setattr(self, 'pose', m),
                                   profile(LATCHED))
        client.create_subscription(Path, 'path', lambda m: setattr(self, 'path', m), profile(LATCHED))
        client.create_subscription(DiagnosticArray, 'diagnostics', self.diagnostics.append,
                                   profile(DIAGNOSTICS_QOS))

    @property
    def markers(self):
        """The latest /map_markers."""
        return self.all_markers[-1] if self.all_markers else None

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


# The demo world (law_nav_sim/worlds/demo.xml) by hand: its halls by floor, its wall paintings
# (how many halls each) and its items; the colours are those msg_docs/map_markers.md names.
DEMO_HALLS = {
    'blue': {((0, 0), (1, 0)), ((1, 0), (2, 0)), ((2, 0), (3, 0))},
    'brick': {((0, 0), (0, 1)), ((0, 1), (0, 2))},
    'concrete': {((1, 0), (1, 1)), ((1, 1), (1, 2))},
    'grass': {((3, 0), (3, 1)), ((3, 1), (3, 2))},
    'wood': {((0, 2), (1, 2)), ((1, 2), (2, 2))},
    'yellow': {((2, 2), (3, 2))},
    'gravel': {((1, 1), (2, 1))},
}
DEMO_WALLS = {'fish': 5, 'tower': 4, 'butterfly': 4}
DEMO_ITEMS = {(0, 0): 'sofa', (2, 0): 'lamp', (1, 1): 'chair', (3, 1): 'easel', (0, 2): 'hatrack',
              (2, 2): 'barstool'}
FLOOR_RGB = {'concrete': (163, 163, 163),   # grey
             'yellow': (241, 196, 15), 'flower': (230, 122, 200),   # pink
             'grass': (91, 176, 74), 'brick': (180, 71, 47),        # red
             'gravel': (201, 180, 138),  # sand
             'wood': (138, 90, 44),      # brown
             'blue': (63, 127, 214)}
WALL_RGB = {'butterfly': (255, 140, 0),   # orange
            'fish': (0, 191, 191),        # teal
            'tower': (38, 38, 38)}        # black
# Two halls of their own world, for the markers of a world changed by /reset
TWO_HALLS = ('<map name="Two"><nodes><node x="0" y="0" item="sofa"></node><node x="1" y="0" item="">'
             '</node><node x="1" y="1" item="lamp"></node></nodes><edges>'
             '<edge node1="0,0" node2="1,0" wall="butterfly" floor="wood"></edge>'
             '<edge node1="1,0" node2="1,1" wall="butterfly" floor="flower"></edge></edges></map>')


def rgb(m):
    """A marker's colour in 0-255 RGB."""
    return tuple(round(255 * v) for v in (m.color.r, m.color.g, m.color.b))


def assert_coloured(markers):
    """Each hall in its floor's colour and each wall painting in its own (LINE_LIST, SPHERE_LIST)."""
    for m in markers:
        kind, _, name = m.ns.partition('/')
        if kind == 'halls':
            assert (m.type, m.scale.x, rgb(m)) == (Marker.LINE_LIST, pytest.approx(0.12), FLOOR_RGB[name])
        elif kind == 'walls':
            assert (m.type, rgb(m)) == (Marker.SPHERE_LIST, WALL_RGB[name])


def drawn(markers):
    """What a MarkerArray draws: {floor: hall cells}, {painting: points}, item labels, node cells."""
    halls = {m.ns.split('/')[1]: {tuple(sorted((cell(a), cell(b))))
                                  for a, b in zip(m.points[::2], m.points[1::2])}
             for m in markers if m.ns.startswith('halls/')}
    walls = {m.ns.split('/')[1]: sorted((round(p.x, 2), round(p.y, 2)) for p in m.points)
             for m in markers if m.ns.startswith('walls/')}
    labels = {cell(m.pose.position): m.text for m in markers if m.ns == 'item_labels'}
    [nodes] = [m for m in markers if m.ns == 'nodes']
    return halls, walls, labels, sorted(cell(p) for p in nodes.points)


def test_map_markers_show_the_world(topics):
    topics.client.spin_until(lambda: topics.markers is not None, '/map_markers')
    markers = topics.markers.markers
    assert markers[0].action == Marker.DELETEALL
    assert {m.header.frame_id for m in markers} == {'map'}
    halls, walls, labels, nodes = drawn(markers)
    assert halls == DEMO_HALLS
    assert {wall: len(points) for wall, points in walls.items()} == {w: 2 * n for w, n in DEMO_WALLS.items()}
    # the gravel hall (1, 1)-(2, 1): a fish on either side of its middle, 0.18 m off its centre line
    assert {(1.5, -0.82), (1.5, -1.18)} <= set(walls['fish'])
    assert labels == DEMO_ITEMS
    assert nodes == [(x, y) for x in range(4) for y in range(3)]
    assert_coloured(markers)
    assert [m.type for m in markers if m.ns == 'items'] == [Marker.CYLINDER] * 6
    assert [m.type for m in markers if m.ns == 'item_labels'] == [Marker.TEXT_VIEW_FACING] * 6


def test_map_markers_are_sent_again_on_every_reset(topics, tmp_path):
    c, world = topics.client, tmp_path / 'two.xml'
    world.write_text(TWO_HALLS)
    c.spin_until(lambda: topics.markers is not None, '/map_markers')
    for name, start in ((str(world), [1, 1, 0]), ('demo', DEFAULT_START), ('demo', DEFAULT_START)):
        seen = len(topics.all_markers)
        assert [r.successful for r in c.set_parameters(world=name, start=start)] == [True, True]
        assert c.reset().success
        c.spin_until(lambda n=seen: len(topics.all_markers) > n, f'/map_markers after the reset to {name}')
        halls, walls, labels, nodes = drawn(topics.all_markers[-1].markers)
        assert_coloured(topics.all_markers[-1].markers)
        if name == 'demo':
            assert (halls, labels) == (DEMO_HALLS, DEMO_ITEMS)
        else:
            assert halls == {'wood': {((0, 0), (1, 0))}, 'flower': {((1, 0), (1, 1))}}
            assert walls == {'butterfly': [(0.5, -0.18), (0.5, 0.18), (0.82, -0.5), (1.18, -0.5)]}
            assert (labels, nodes) == ({(0, 0): 'sofa', (1, 1): 'lamp'}, [(0, 0), (1, 0), (1, 1)])


def test_robot_pose_and_a_path_that_grows_by_one_pose_per_move(topics):
    c = topics.client
    assert [r.successful for r in c.set_parameters(world='demo', start=DEFAULT_START)] == [True, True]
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


def reported(topics, seq):
    """The first sim /diagnostics status (and its values) from now on that counts ``seq`` observations."""
    def latest():
        status = topics.diagnostics[-1].status[0] if topics.diagnostics else None
        return status if status and {kv.key: kv.value for kv in status.values}['observations'] == str(seq) \
            else None
    topics.client.spin_until(latest, f'/diagnostics with observation {seq}', 10)
    status = latest()
    return status, {kv.key: kv.value for kv in status.values}


def test_diagnostics_once_a_second_with_the_sims_state(topics):
    c = topics.client
    assert [r.successful for r in c.set_parameters(world='demo', start=DEFAULT_START)] == [True, True]
    assert c.reset().success
    _, before = reported(topics, c.observation['seq'])
    assert (before['step'], before['pose']) == ('0', '[0, 0, 90]')
    for action in ('forward', 'jump', 'right'):
        c.act(action)
    status, after = reported(topics, c.observation['seq'])
    episode = c.observation['episode']
    assert (status.name, status.level, status.hardware_id) == ('sim', DiagnosticStatus.OK, 'law_nav')
    assert status.message == f'world demo, episode {episode}, 1 client(s) on /action'
    assert {k: v for k, v in after.items() if k not in ('actions', 'rejected_actions')} == {
        'world': 'demo', 'episode': str(episode), 'step': '2', 'observations': str(c.observation['seq']),
        'action_publishers': '1', 'pose': '[1, 0, 180]'}
    assert (int(after['actions']) - int(before['actions']),
            int(after['rejected_actions']) - int(before['rejected_actions'])) == (3, 1)   # jump
    seen = len(topics.diagnostics)
    c.spin_until(lambda: len(topics.diagnostics) >= seen + 2, 'two more /diagnostics', 10)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec / 1e9 for m in topics.diagnostics[-2:]]
    assert 0.5 < stamps[1] - stamps[0] < 1.5
