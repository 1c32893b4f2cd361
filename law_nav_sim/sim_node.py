"""The SAIL simulator node (``ros2 run law_nav sim``): actions in, observations out.

Topics, service and parameters are documented in ``msg_docs/``. The node is a thin adapter:
all bookkeeping is in ``law_nav_sim.episode.Episodes``. For RViz it also publishes the world on
``/map_markers``, the pose on ``/robot_pose`` and the episode's path on ``/path``
(``law_nav_sim.rviz``), and its state on ``/diagnostics`` once a second. Where the optional
packages are installed it also publishes the observation as a typed message on
``/observation_typed`` (law_nav_interfaces, ``law_nav_sim.typed``) and the robot's ``map`` ->
``base_link`` transform on ``/tf`` (tf2_msgs: ``msg_docs/tf.md``); where not, one log line says so.
"""
import json
import math
import sys

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Pose2D, PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from std_msgs.msg import String
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from law_nav_sim import rviz, typed
from law_nav_sim.episode import Episodes, load, pose_dict, start_pose
from law_nav_sim.interface import (
    ACTION,
    ACTION_BACKLOG,
    DEFAULT_START,
    DEFAULT_WORLD,
    DIAGNOSTICS,
    DIAGNOSTICS_PERIOD,
    EPISODE_END,
    MAP_MARKERS,
    OBSERVATION,
    OBSERVATION_TYPED,
    PATH,
    POSE,
    RESET,
    ROBOT_POSE,
    SIM_NODE,
    TF,
    publisher,
    subscription,
)
from law_nav_sim.node_main import run_node
from law_nav_sim.world import WorldError

try:
    from tf2_msgs.msg import TFMessage  # a ROS 2 install has it; the PyPI wheels do not
    NO_TF = ''
except ImportError as e:
    NO_TF = f'tf2_msgs is not installed ({e}; a ROS 2 Jazzy install has it: msg_docs/tf.md)'

PARAMETERS = {   # name: (default, description)
    'world': (DEFAULT_WORLD, 'world to load on /reset: grid, jelly, l (SAIL corpus, from '
                             '$LAW_NAV_DATA), demo, or the path of a map XML file'),
    'start': (DEFAULT_START, 'start pose [x, y, heading] used on /reset; heading 0 north, 90 east, '
                             '180 south, 270 west (y grows downward)'),
}


class SimNode(Node):
    """Run one SAIL world: execute ``/action`` words, publish ``/observation`` and ``/pose``."""

    def __init__(self, **kwargs):
        """Declare the parameters and start the first episode; raise WorldError if they are bad."""
        super().__init__(SIM_NODE, **kwargs)
        for name, (default, about) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=about))
        self.episodes = Episodes()
        first = self.episodes.reset(self._world_param(), self._start_param())
        self.add_on_set_parameters_callback(self._check_parameters)
        self.observation_pub = publisher(self, String, OBSERVATION)
        self.pose_pub = publisher(self, Pose2D, POSE)
        self.episode_end_pub = publisher(self, String, EPISODE_END)
        self.markers_pub = publisher(self, MarkerArray, MAP_MARKERS)
        self.robot_pose_pub = publisher(self, PoseStamped, ROBOT_POSE)
        self.path_pub = publisher(self, Path, PATH)
        self.diagnostics_pub = publisher(self, DiagnosticArray, DIAGNOSTICS)
        self.typed_pub = None if typed.MISSING else publisher(self, typed.Observation, OBSERVATION_TYPED)
        self.tf_pub = None if NO_TF else publisher(self, TFMessage, TF)
        for off, why in (('/observation_typed', typed.MISSING), ('/tf', NO_TF)):
            if why:
                self.get_logger().info(f'no {off}: {why}')
        self.action_sub = subscription(self, String, ACTION, self._on_action, ACTION_BACKLOG)
        self.create_service(Trigger, RESET, self._on_reset)
        self.actions = self.rejected = 0
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        if self.tf_pub:   # repeated with a fresh stamp, as a transform broadcaster does
            self.create_timer(DIAGNOSTICS_PERIOD, self._publish_tf)
        self._publish_map()
        self._publish(first)
        self.get_logger().info(f'ready: world {first["world"]}, start {self._start_param()}')

    def _world_param(self):
        return self.get_parameter('world').value

    def _start_param(self):
        return list(self.get_parameter('start').value)

    def _check_parameters(self, parameters):
        """Refuse a world that does not load, or a start that is not a pose of the world."""
        values = {p.name: p.value for p in parameters}
        try:
            world = load(values.get('world', self._world_param()))
            if 'start' in values:
                start_pose(world, values['start'])
        except WorldError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _on_action(self, msg):
        observation, summary = self.episodes.act(msg.data)
        self.actions += 1
        if observation['result'] == 'rejected':
            self.rejected += 1
            self.get_logger().warning(observation['error'])
        if summary is not None:
            self.episode_end_pub.publish(String(data=json.dumps(summary)))
        self._publish(observation, summary['path'] if summary else None)

    def _on_reset(self, request, response):
        try:
            observation = self.episodes.reset(self._world_param(), self._start_param())
        except WorldError as e:   # e.g. start no longer fits a world set after it
            response.success, response.message = False, str(e)
            self.get_logger().warning(f'reset refused: {e}')
            return response
        self._publish_map()
        self._publish(observation)
        response.success = True
        response.message = (f'episode {observation["episode"]}: world {observation["world"]}, '
                            f'start {self._start_param()}')
        self.get_logger().info(response.message)
        return response

    def _publish(self, observation, ended_path=None):
        """Publish an observation and its pose; /path is the episode's, or the one that just ended.

        The stamped messages carry the moment the observation is published (taken before it is).
        """
        stamp = self.get_clock().now().to_msg()
        self.observation_pub.publish(String(data=json.dumps(observation)))
        pose = observation['pose']
        self.pose_pub.publish(Pose2D(x=float(pose['x']), y=float(pose['y']),
                                     theta=math.radians(pose['heading'])))
        self.robot_pose_pub.publish(rviz.pose_stamped(pose, stamp))
        poses = ended_path or [pose_dict(p) for p in self.episodes.path]
        self.path_pub.publish(rviz.path(poses, stamp))
        self._publish_tf(stamp)
        if self.typed_pub:
            self.typed_pub.publish(typed.observation(observation))

    def _publish_tf(self, stamp=None):
        """Publish the robot's map -> base_link transform on /tf, stamped ``stamp`` or now (with tf2_msgs)."""
        if self.tf_pub:
            stamp = stamp or self.get_clock().now().to_msg()
            self.tf_pub.publish(TFMessage(transforms=[rviz.transform(pose_dict(self.episodes.pose), stamp)]))

    def _publish_map(self):
        self.markers_pub.publish(rviz.map_markers(self.episodes.world,
                                                  self.get_clock().now().to_msg()))

    def _publish_diagnostics(self):
        e = self.episodes
        drivers = self.action_sub.get_publisher_count()
        values = {'world': e.world_name, 'episode': e.episode, 'step': len(e.actions),
                  'observations': e.seq, 'actions': self.actions, 'rejected_actions': self.rejected,
                  'action_publishers': drivers, 'pose': list(e.pose)}
        message = f'world {e.world_name}, episode {e.episode}, ' + \
            (f'{drivers} client(s) on /action' if drivers else 'no client on /action')
        self.diagnostics_pub.publish(rviz.diagnostics(self.get_clock().now().to_msg(),
                                                      self.get_name(), 'ok', message, values))


def main(args=None):
    """Run the sim until Ctrl-C or SIGTERM; return 1 if the initial parameters are bad."""
    return run_node(SimNode, 'sim', (WorldError, ParameterException), args,
                    __doc__, PARAMETERS)


if __name__ == '__main__':
    sys.exit(main())
