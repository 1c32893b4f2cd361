"""The law_nav graph's interface, defined once: topic names, message types and QoS (``msg_docs/``).

Every node, client, the recorder and the bag writer take their topics and profiles from here.
A profile is plain data (``Qos``); ``profile(qos)`` turns it into an rclpy ``QoSProfile`` (rclpy is
imported only then, so that the bag writer, which reads these topics, runs without ROS).
"""
from typing import NamedTuple


class Qos(NamedTuple):
    """A reliable profile: how many messages it keeps, and whether late joiners get the last one."""

    depth: int
    latched: bool   # transient local; otherwise volatile


# /observation, /pose, /episode_end, /episode and the RViz topics keep their last message for
# late joiners.
LATCHED = Qos(1, True)
ACTION_QOS = Qos(10, False)
# The /action subscriptions (the sim's, PlannerClient's) keep a deep backlog: a burst is taken whole
# and in order (with depth 10, a burst of 20 lost half its actions). Publishers may use ACTION_QOS.
ACTION_BACKLOG = Qos(1000, False)
DIAGNOSTICS_QOS = Qos(10, False)
# /instruction and /outcome: nothing is dropped while at most 1000 are in flight (a burst of 1000
# with depth 100 lost 80-90% of them: docs/RELIABILITY.md).
RELIABLE = Qos(1000, False)
# /observation as the planner reads it: the latest on joining (transient local), then every one,
# even while callbacks fall behind (a reset and the answer just before it both arrive).
EVERY_OBSERVATION = Qos(100, True)
DIAGNOSTICS_PERIOD = 1.0   # seconds between /diagnostics messages (and /tf's repeats)
# /tf as tf2_ros' TransformBroadcaster offers it (RViz subscribes so: reliable, volatile, depth 100)
TF_QOS = Qos(100, False)

STRING, POSE2D = 'std_msgs/msg/String', 'geometry_msgs/msg/Pose2D'


class Topic(NamedTuple):
    """A topic: its name (relative, as nodes create it), message type and the QoS it is offered with."""

    name: str
    type: str
    qos: Qos


ACTION = Topic('action', STRING, ACTION_QOS)
OBSERVATION = Topic('observation', STRING, LATCHED)
POSE = Topic('pose', POSE2D, LATCHED)
EPISODE_END = Topic('episode_end', STRING, LATCHED)
MAP_MARKERS = Topic('map_markers', 'visualization_msgs/msg/MarkerArray', LATCHED)
ROBOT_POSE = Topic('robot_pose', 'geometry_msgs/msg/PoseStamped', LATCHED)
PATH = Topic('path', 'nav_msgs/msg/Path', LATCHED)
DIAGNOSTICS = Topic('diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS)
INSTRUCTION = Topic('instruction', STRING, RELIABLE)
OUTCOME = Topic('outcome', STRING, RELIABLE)
PLAN = Topic('plan', 'nav_msgs/msg/Path', LATCHED)
EPISODE = Topic('episode', STRING, LATCHED)   # law-nav record: which instruction an episode follows
# law_nav_interfaces' typed twins of /observation and /outcome (msg_docs/interfaces.md), with their QoS
OBSERVATION_TYPED = Topic('observation_typed', 'law_nav_interfaces/msg/Observation', LATCHED)
OUTCOME_TYPED = Topic('outcome_typed', 'law_nav_interfaces/msg/Outcome', RELIABLE)
TF = Topic('tf', 'tf2_msgs/msg/TFMessage', TF_QOS)   # the sim's map -> base_link (msg_docs/tf.md)
FOLLOW_INSTRUCTION = 'follow_instruction'   # the planner's law_nav_interfaces/action/FollowInstruction
RESET = 'reset'          # the sim's std_srvs/srv/Trigger service
SIM_NODE = 'sim'         # the sim node's name (its parameters: world, start)
PLANNER_NODE = 'planner'   # the planner node's name (its /diagnostics status is named so)
# the standard messages for RViz (msg_docs/rviz.md) and the diagnostics tools, from the sim and the planner
RVIZ_TOPICS = (MAP_MARKERS, ROBOT_POSE, PATH, PLAN, DIAGNOSTICS)
DEFAULT_WORLD = 'demo'
DEFAULT_START = [0, 0, 90]   # the demo world's sofa corner, facing east along the blue hall


def profile(qos):
    """The rclpy ``QoSProfile`` of ``qos`` (a ``Qos``, or a ``Topic``'s)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    qos = qos.qos if isinstance(qos, Topic) else qos
    return QoSProfile(depth=qos.depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if qos.latched
                      else DurabilityPolicy.VOLATILE)


def publisher(node, msg_class, topic, qos=None):
    """``node``'s publisher of ``topic`` (a ``Topic``), with its QoS unless ``qos`` is given."""
    return node.create_publisher(msg_class, topic.name, profile(qos or topic.qos))


def subscription(node, msg_class, topic, callback, qos=None, **kwargs):
    """``node``'s subscription to ``topic`` (a ``Topic``), with its QoS unless ``qos`` is given."""
    return node.create_subscription(msg_class, topic.name, callback, profile(qos or topic.qos),
                                    **kwargs)
