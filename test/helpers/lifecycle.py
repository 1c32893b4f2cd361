"""The planner's lifecycle services and its /diagnostics, as the lifecycle and parameter tests drive them."""
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.srv import ChangeState, GetState

from helpers.graph import TIMEOUT
from law_nav_sim.interface import DIAGNOSTICS_QOS, profile


class Lifecycle:
    """The planner's lifecycle services and its /diagnostics, from a PlannerClient."""

    def __init__(self, c):
        self.c, self.diagnostics, self.messages = c, [], []   # planner statuses, their arrays
        self.change = c.create_client(ChangeState, '/planner/change_state')
        self.get = c.create_client(GetState, '/planner/get_state')
        c.create_subscription(DiagnosticArray, 'diagnostics', self._on_diagnostics, profile(DIAGNOSTICS_QOS))
        c.spin_until(lambda: self.change.service_is_ready() and self.get.service_is_ready(),
                     'lifecycle services', TIMEOUT)

    def _on_diagnostics(self, msg):
        if mine := [s for s in msg.status if s.name == 'planner']:
            self.diagnostics += mine
            self.messages.append(msg)

    def state(self):
        return self.c.call(self.get.call_async(GetState.Request()), 'get_state', TIMEOUT).current_state.label

    def transition(self, transition):
        request = ChangeState.Request()
        request.transition.id = transition
        return self.c.call(self.change.call_async(request), 'change_state', TIMEOUT).success

    def status(self):
        """The level and values of the next planner /diagnostics status."""
        seen = len(self.diagnostics)
        self.c.spin_until(lambda: len(self.diagnostics) > seen, 'planner /diagnostics', TIMEOUT)
        return self.latest()

    def latest(self):
        status = self.diagnostics[-1]
        return status.level, {kv.key: kv.value for kv in status.values}

    def until(self, **values):
        """Wait until the latest planner /diagnostics status has ``values``; return its level and values."""
        self.c.spin_until(lambda: self.diagnostics and values.items() <= self.latest()[1].items(),
                          f'planner /diagnostics with {values}', TIMEOUT)
        return self.latest()
