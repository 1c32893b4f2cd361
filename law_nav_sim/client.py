"""A plain-rclpy client of the sim: send actions, follow observations, set parameters, reset."""
import json
import time
from contextlib import contextmanager

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import String
from std_srvs.srv import Trigger

from law_nav_sim.interface import ACTION, EPISODE_END, OBSERVATION, RESET, SIM_NODE, publisher, subscription

TIMEOUT = 30.0   # seconds; generous, for a loaded machine
RESEND = 5.0     # seconds without a response before a parameter request is sent again (call_resending)


class SimClient(Node):
    """A client of the sim: publishes ``/action``, follows ``/observation`` and ``/episode_end``."""

    def __init__(self, name='law_nav_drive', sim=SIM_NODE, **kwargs):
        """Create the endpoints; ``sim`` is the sim node's name, for its parameters."""
        super().__init__(name, **kwargs)
        self.observation = None   # the latest observation, as a dict
        self.episodes = []        # every /episode_end summary received, as dicts
        self.action_pub = publisher(self, String, ACTION)
        subscription(self, String, OBSERVATION, self._on_observation)
        subscription(self, String, EPISODE_END, self._on_episode_end)
        self.reset_client = self.create_client(Trigger, RESET)
        self.parameters = AsyncParameterClient(self, sim)
        self.spinner = SingleThreadedExecutor(context=self.context)
        self.spinner.add_node(self)

    def _on_observation(self, msg):
        self.observation = json.loads(msg.data)

    def _on_episode_end(self, msg):
        self.episodes.append(json.loads(msg.data))

    def spin_until(self, done, what, timeout=TIMEOUT):
        """Process callbacks until ``done()`` is true; raise TimeoutError naming ``what``."""
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                raise TimeoutError(f'no {what} within {timeout} s')
            self.spinner.spin_once(timeout_sec=0.05)

    def wait_ready(self, timeout=TIMEOUT):
        """Wait until the sim subscribes to our actions and its latched observation arrived."""
        self.spin_until(lambda: self.action_pub.get_subscription_count() > 0
                        and self.observation is not None, 'sim (/action match, /observation)',
                        timeout)
        return self.observation

    def act(self, action, timeout=TIMEOUT):
        """Publish one action word and return the observation it produced."""
        seq = self.observation['seq']
        self.action_pub.publish(String(data=action))
        self.spin_until(lambda: self.observation['seq'] > seq,
                        f'observation after action {action[:40]!r}', timeout)
        return self.observation

    def episode_end(self, episode, timeout=TIMEOUT):
        """Wait for and return the /episode_end summary of ``episode``."""
        def find():
            return next((e for e in self.episodes if e['episode'] == episode), None)
        self.spin_until(find, f'/episode_end of episode {episode}', timeout)
        return find()

    def call(self, future, what, timeout=TIMEOUT):
        """Spin until ``future`` is done and return its result."""
        self.spin_until(future.done, what, timeout)
        return future.result()

    def call_resending(self, send, what, timeout=TIMEOUT):
        """Return the result of the request ``send()`` makes (it returns a future), re-sent every RESEND s.

        A sim killed and restarted leaves its old service endpoints in discovery until their lease
        ends, so a service looks ready while the new sim has not yet matched it: the request is lost
        and no response ever comes. Only a request that may be repeated is sent so (setting a
        parameter to a value; not /reset, which starts an episode); the first response is returned.
        """
        deadline = time.monotonic() + timeout
        futures = []
        while not any(f.done() for f in futures):
            futures.append(send())
            try:
                self.spin_until(lambda: any(f.done() for f in futures), what,
                                min(RESEND, max(0.0, deadline - time.monotonic())))
            except TimeoutError:
                if time.monotonic() >= deadline:
                    raise TimeoutError(f'no {what} within {timeout} s ({len(futures)} requests sent)') \
                        from None
        return next(f for f in futures if f.done()).result()

    def set_parameters(self, timeout=TIMEOUT, **values):
        """Set sim parameters one by one, in the order given; return their SetParametersResults."""
        self.spin_until(self.parameters.services_are_ready, 'sim parameter services', timeout)
        parameters = [Parameter(k, value=v) for k, v in values.items()]
        return self.call_resending(lambda: self.parameters.set_parameters(parameters),
                                   'set_parameters response', timeout).results

    def reset(self, timeout=TIMEOUT):
        """Call ``/reset``; return the Trigger response (after its observation, if it succeeded)."""
        self.spin_until(self.reset_client.service_is_ready, '/reset service', timeout)
        seq = self.observation['seq']
        response = self.call(self.reset_client.call_async(Trigger.Request()), '/reset', timeout)
        if response.success:
            self.spin_until(lambda: self.observation['seq'] > seq, 'observation after /reset',
                            timeout)
        return response


@contextmanager
def connect(name='law_nav_drive', timeout=TIMEOUT):
    """Yield a ready SimClient in its own rclpy context; shut the context down afterwards."""
    context = Context()
    rclpy.init(context=context)
    try:
        client = SimClient(name, context=context)
        client.wait_ready(timeout)
        yield client
        client.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
