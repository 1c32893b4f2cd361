"""What RViz shows of a SAIL world: standard messages in frame ``map``, one cell = 1 m.

Frame ``map`` follows REP 103 (x east, y north, z up). The SAIL y axis grows downward, so a cell
(x, y) sits at (x, -y) in ``map``, and a heading h (degrees clockwise from north) is the yaw
pi/2 - radians(h) about z: east (90) is yaw 0, north (0) is yaw pi/2. ``msg_docs/rviz.md``
documents the topics; ``rviz/law_nav.rviz`` displays them.
"""
import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Quaternion, TransformStamped, Vector3
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from law_nav_sim import palette
from law_nav_sim.interface import RVIZ_TOPICS

FRAME = 'map'
ROBOT_FRAME = 'base_link'    # the robot's frame: its map -> base_link transform is the pose (/tf)
TOPICS = {f'/{t.name}': t.type for t in RVIZ_TOPICS}   # topic: message type, as RViz and `ros2 topic` name it
FLOOR_COLOURS = {floor: palette.rgb(colour) for floor, colour in palette.FLOOR_COLOURS.items()}   # hall RGB
WALL_COLOURS = {'butterfly': (1.00, 0.55, 0.00), 'fish': (0.00, 0.75, 0.75),
                'tower': (0.15, 0.15, 0.15)}
UNKNOWN = (1.0, 1.0, 1.0)    # a floor or wall painting not in the SAIL vocabulary
ITEM_COLOUR = (0.45, 0.20, 0.60)
NODE_COLOUR = (0.85, 0.85, 0.85)
HALL_WIDTH = 0.12            # metres: line width of a hall
WALL_OFFSET = 0.18           # metres from the hall's centre line to a wall painting marker
LEVELS = {'ok': DiagnosticStatus.OK, 'warn': DiagnosticStatus.WARN,
          'error': DiagnosticStatus.ERROR}


def point(x, y, z=0.0):
    """The ``map`` point of SAIL cell (x, y), ``z`` metres up."""
    return Point(x=float(x), y=-float(y), z=float(z))


def yaw_of(heading):
    """The REP 103 yaw (radians, counter-clockwise from east) of a SAIL heading in degrees."""
    return math.pi / 2 - math.radians(heading)


def quaternion(heading):
    """The orientation of a SAIL heading as a quaternion about z."""
    yaw = yaw_of(heading)
    return Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def colour(rgb, alpha=1.0):
    """A ColorRGBA."""
    return ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=alpha)


def pose_stamped(pose, stamp):
    """A PoseStamped in ``map`` of a pose dict {x, y, heading} or Pose."""
    x, y, heading = (pose['x'], pose['y'], pose['heading']) if isinstance(pose, dict) else pose
    msg = PoseStamped(header=Header(frame_id=FRAME, stamp=stamp))
    msg.pose.position, msg.pose.orientation = point(x, y), quaternion(heading)
    return msg


def transform(pose, stamp):
    """The ``map`` -> ``base_link`` TransformStamped of a pose dict {x, y, heading}."""
    at = point(pose['x'], pose['y'])
    msg = TransformStamped(header=Header(frame_id=FRAME, stamp=stamp), child_frame_id=ROBOT_FRAME)
    msg.transform.translation = Vector3(x=at.x, y=at.y, z=at.z)
    msg.transform.rotation = quaternion(pose['heading'])
    return msg


def path(poses, stamp):
    """A nav_msgs/Path in ``map`` through ``poses`` (dicts or Poses)."""
    return Path(header=Header(frame_id=FRAME, stamp=stamp),
                poses=[pose_stamped(p, stamp) for p in poses])


def _marker(stamp, ns, ident, kind, rgb, scale, alpha=1.0):
    m = Marker(header=Header(frame_id=FRAME, stamp=stamp), ns=ns, id=ident, type=kind,
               action=Marker.ADD, color=colour(rgb, alpha))
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    return m


def map_markers(world, stamp):
    """The MarkerArray of ``world``: halls, wall paintings, intersections and labelled items.

    The first marker deletes whatever an earlier world left. Then, per floor pattern, one
    LINE_LIST ``halls/<floor>`` with two points per hall; per wall painting, one SPHERE_LIST
    ``walls/<painting>`` with a point on either side of each hall's middle; one SPHERE_LIST
    ``nodes`` of every intersection; per item, a CYLINDER ``items`` and a TEXT_VIEW_FACING
    ``item_labels`` naming it.
    """
    markers = [Marker(header=Header(frame_id=FRAME, stamp=stamp), action=Marker.DELETEALL)]
    floors, walls = {}, {}
    for pair, hall in sorted(world.halls.items(), key=lambda kv: sorted(kv[0])):
        a, b = sorted(pair)
        floors.setdefault(hall.floor, []).extend([point(*a), point(*b)])
        if hall.wall:
            (ax, ay), (bx, by) = a, b
            mx, my = (ax + bx) / 2, (ay + by) / 2
            dx, dy = (0, WALL_OFFSET) if ay == by else (WALL_OFFSET, 0)   # across the hall
            walls.setdefault(hall.wall, []).extend([point(mx - dx, my - dy, 0.1),
                                                    point(mx + dx, my + dy, 0.1)])
    for i, (floor, points) in enumerate(sorted(floors.items())):
        m = _marker(stamp, f'halls/{floor or "none"}', i, Marker.LINE_LIST,
                    FLOOR_COLOURS.get(floor, UNKNOWN), (HALL_WIDTH, 0.0, 0.0))
        m.points = points
        markers.append(m)
    for i, (wall, points) in enumerate(sorted(walls.items())):
        m = _marker(stamp, f'walls/{wall}', i, Marker.SPHERE_LIST,
                    WALL_COLOURS.get(wall, UNKNOWN), (0.12, 0.12, 0.12))
        m.points = points
        markers.append(m)
    nodes = _marker(stamp, 'nodes', 0, Marker.SPHERE_LIST, NODE_COLOUR, (0.2, 0.2, 0.05))
    nodes.points = [point(x, y) for x, y in sorted(world.items)]
    markers.append(nodes)
    for i, ((x, y), item) in enumerate(sorted((c, it) for c, it in world.items.items() if it)):
        body = _marker(stamp, 'items', i, Marker.CYLINDER, ITEM_COLOUR, (0.25, 0.25, 0.3))
        body.pose.position = point(x, y, 0.15)
        label = _marker(stamp, 'item_labels', i, Marker.TEXT_VIEW_FACING, (1.0, 1.0, 1.0),
                        (0.0, 0.0, 0.25))
        label.pose.position, label.text = point(x, y, 0.5), item
        markers += [body, label]
    return MarkerArray(markers=markers)


def diagnostics(stamp, name, level, message, values):
    """A DiagnosticArray with one status of node ``name``.

    ``level`` is ok, warn or error; ``values`` ({key: value}) are shown as strings.
    """
    status = DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                              hardware_id='law_nav',
                              values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    return DiagnosticArray(header=Header(stamp=stamp), status=[status])
