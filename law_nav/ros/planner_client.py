"""A plain-rclpy client of the planner and the sim: send instructions, watch actions and outcomes."""
import json
import uuid
from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from std_msgs.msg import String

from law_nav import wire
from law_nav_sim import interface
from law_nav_sim.client import TIMEOUT, SimClient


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
        self.instruction_pub = interface.publisher(self, String, interface.INSTRUCTION)
        self.outcome_sub = interface.subscription(self, String, interface.OUTCOME, self._on_outcome)
        # every action of a burst, as the sim takes them (depth 10 kept only the last 10 of 55)
        self.action_sub = interface.subscription(self, String, interface.ACTION, self._on_action,
                                                 interface.ACTION_BACKLOG)
        if on_observation:   # every observation, even when callbacks fall behind
            interface.subscription(self, String, interface.OBSERVATION,
                                   lambda m: on_observation(json.loads(m.data)), interface.EVERY_OBSERVATION)

    def _on_outcome(self, msg):
        outcome = json.loads(msg.data)
        self.outcomes[outcome['id']] = outcome

    def _on_action(self, msg):
        self.actions.append(msg.data)


    def planner_ready(self):
        """True once the planner subscribes to instructions and publishes outcomes and actions."""
        return self.instruction_pub.get_subscription_count() > 0 and \
            self.outcome_sub.get_publisher_count() > 0 and \
            self.action_sub.get_publisher_count() > 1   # the planner's and our own

    def wait_planner(self, timeout=TIMEOUT):
        """Wait until ``planner_ready()``."""
        self.spin_until(self.planner_ready, 'planner (/instruction, /outcome and /action matched)',
                        timeout)

    def reset_to(self, start, timeout=TIMEOUT):
        """Reset the sim to pose ``start``; return its reset observation's seq (for ``min_seq``)."""
        [result] = self.set_parameters(timeout, start=list(start))
        if not result.successful:
            raise ValueError(f'start {list(start)} refused by the sim: {result.reason}')
        if not (response := self.reset(timeout)).success:
            raise ValueError(f'/reset refused: {response.message}')
        return self.observation['seq']

    def send(self, instruction, ident=None, min_seq=None, reorient=None):
        """Publish a text (or a list of sentences) as a JSON instruction with an id; return the id.

        Without ``ident`` an id is made up; ``reorient`` (True or False) overrides the planner's
        parameter for this instruction.
        """
        ident = ident or uuid.uuid4().hex[:12]
        self.instruction_pub.publish(String(data=wire.instruction(instruction, ident, min_seq, reorient)))
        return ident

    def outcome(self, ident, timeout=TIMEOUT):
        """Wait for and return the outcome of instruction ``ident``."""
        self.spin_until(lambda: ident in self.outcomes, f'outcome of instruction {ident}', timeout)
        return self.outcomes[ident]

    def instruct(self, instruction, timeout=TIMEOUT, **kwargs):
        """Send one instruction (see ``send``) and return its outcome."""
        return self.outcome(self.send(instruction, **kwargs), timeout)


@contextmanager
def planner_client(name='law_nav_instruct', cls=PlannerClient, **kwargs):
    """Yield a ``cls`` client in its own rclpy context (not waiting for anything); shut it down after."""
    context = Context()
    rclpy.init(context=context)
    client = None
    try:
        client = cls(name, context=context, **kwargs)
        yield client
    finally:
        if client is not None:   # the executor first, also when a wait failed
            client.spinner.shutdown()
            client.destroy_node()
        rclpy.try_shutdown(context=context)
