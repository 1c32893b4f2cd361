"""The planner's logic without ROS: a Planner wired to the real sim bookkeeping (Episodes) in this process."""
import queue

from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav_sim.episode import Episodes


class InProcess:
    """A Planner wired straight to an Episodes sim: each action is answered at once.

    It decodes greedily unless ``decode`` is given (these tests follow the planner step by step).
    """

    def __init__(self, policy, **settings):
        self.sim, self.outcomes = Episodes(), queue.Queue()
        self.planner = Planner(policy, Settings(**{'decode': 'greedy', **settings}), self.act,
                               self.outcomes.put)

    def act(self, action):
        self.planner.observe(self.sim.act(action)[0])

    def reset(self, world, start):
        self.planner.observe(self.sim.reset(world, list(start)))

    def run(self, data):
        self.planner.instruct(data)
        return self.outcomes.get(timeout=60)
