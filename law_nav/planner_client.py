"""A plain-rclpy client of the planner and the sim: send instructions, watch actions and outcomes."""
import json
import uuid
from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from law_nav.planner_node import RELIABLE
from law_nav_sim.drive import TIMEOUT, SimClient
from law_nav_sim.sim_node import ACTION_QOS

EVERY_OBSERVATION = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)


class PlannerClient(SimClient):
    """A SimClient that also publishes ``/instruction`` and follows ``/action`` and ``/outcome``.

    ``on_observation(dict)`` is called as each observation arrives.
    """

    def __init__(self, name='law_nav_instruct', on_observation=None, **kwargs):
        """Create the endpoints (and the sim client's)."""
        super().__init__(name, **kwargs)
        self.outcomes = {}    # id -> outcome dict
        self.actions = []     # every action word seen on /action
        self.on_observation = on_observation
        self.instruction_pub = self.create_publisher(String, 'instruction', RELIABLE)
        self.outcome_sub = self.create_subscription(String, 'outcome', self._on_outcome, RELIABLE)
        self.action_sub = self.create_subscription(String, 'action', self._on_action, ACTION_QOS)
        if on_observation:   # every observation, even when callbacks fall behind
            self.create_subscription(String, 'observation', lambda m: on_observation(json.loads(m.data)),
                                     EVERY_OBSERVATION)

    def _on_outcome(self, msg):
        outcome = json.loads(msg.data)
        self.outcomes[outcome['id']] = outcome

    def _on_action(self, msg):
        self.actions.append(msg.data)


    def wait_planner(self, timeout=TIMEOUT):
        """Wait until the planner subscribes to instructions and publishes outcomes and actions."""
        self.spin_until(lambda: self.instruction_pub.get_subscription_count() > 0
                        and self.outcome_sub.get_publisher_count() > 0
                        and self.action_sub.get_publisher_count() > 1,   # planner and us
                        'planner (/instruction, /outcome and /action matched)', timeout)

    def send(self, text, ident=None, min_seq=None):
        """Publish one instruction as JSON with an id (made up if not given); return the id."""
        ident = ident or uuid.uuid4().hex[:12]
        message = {'id': ident, 'text': text}
        if min_seq is not None:
            message['min_seq'] = min_seq
        self.instruction_pub.publish(String(data=json.dumps(message)))
        return ident

    def outcome(self, ident, timeout=TIMEOUT):
        """Wait for and return the outcome of instruction ``ident``."""
        self.spin_until(lambda: ident in self.outcomes, f'outcome of instruction {ident}', timeout)
        return self.outcomes[ident]

    def instruct(self, text, timeout=TIMEOUT, **kwargs):
        """Send one instruction and return its outcome."""
        return self.outcome(self.send(text, **kwargs), timeout)


@contextmanager
def planner_client(name='law_nav_instruct', **kwargs):
    """Yield a PlannerClient in its own rclpy context (not waiting for anything); shut it down after."""
    context = Context()
    rclpy.init(context=context)
    client = None
    try:
        client = PlannerClient(name, context=context, **kwargs)
        yield client
    finally:
        if client is not None:   # the executor first, also when a wait failed
            client.spinner.shutdown()
            client.destroy_node()
        rclpy.try_shutdown(context=context)
