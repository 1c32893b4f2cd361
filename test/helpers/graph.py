"""Live graphs for the planner tests: sim and planner subprocesses, a client in this process."""
import os
import signal
import sys
from contextlib import contextmanager

from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from helpers.processes import sim_process
from law_nav.ros.planner_client import PlannerClient, planner_client

PLANNER = [sys.executable, '-m', 'law_nav.ros.planner_node']
TIMEOUT = 60.0   # generous: the machine is shared with training runs
# Start-up of a sim and a planner: a wait on the event, so only a failure takes this long (at load
# 14 on 2 cores a planner took 110 s to be ready; three ros tests failed on a 60 s wait).
STARTUP = 5 * TIMEOUT
# A planner that outwaits every test wait: a paused (SIGSTOPped) sim never races its timeout.
PATIENT = f'observation_timeout:={10 * TIMEOUT}'

WALK = ['forward'] * 3            # the walker from the demo start (0, 0, 90) to the wall at (3, 0)
AT_WALL = {'x': 3, 'y': 0, 'heading': 90}


def warm_up(c):
    """Run one instruction end to end (so the planner and the sim have matched), then reset the
    sim to the demo start; return the reset's seq, for the next instruction's min_seq."""
    assert c.instruct('go forward', TIMEOUT)['status'] == 'stopped'
    return c.reset_to([0, 0, 90])


@contextmanager
def planner_process(model, *params):
    """Run a planner on ``model`` with ``-p name:=value`` parameters; interrupt it afterwards.

    Without ``decode:=...`` among ``params`` it decodes greedily, not by the planner's default (beam):
    the tests' hand-set and tiny models are made to walk step by step (beam search prefers their
    stop at once, test_hand_model), and the tests expect what greedy.follow does. The planner's own
    defaults are pinned by test_planner_defaults and the demo tests.
    """
    if not any(p.startswith('decode:=') for p in params):
        params = ('decode:=greedy', *params)
    with sim_process(f'model:={model}', *params, command=PLANNER) as planner:
        yield planner


@contextmanager
def client(sim=True, cls=PlannerClient):
    """A ``cls`` client matched with the planner (and, if ``sim``, with the sim's observation)."""
    with planner_client('law_nav_test', cls) as c:
        if sim:
            c.wait_ready(STARTUP)
        c.wait_planner(STARTUP)
        yield c


@contextmanager
def running(model, *params, sim=()):
    """A sim (with ``sim`` parameters), a planner on ``model`` with ``params`` and a client matched
    with both: yields (sim, planner, client)."""
    with sim_process(*sim) as sim_child, planner_process(model, *params) as planner, client() as c:
        yield sim_child, planner, c


@contextmanager
def paused(process):
    """SIGSTOP a subprocess (it stops answering, its DDS state intact); SIGCONT afterwards."""
    os.kill(process.proc.pid, signal.SIGSTOP)
    try:
        yield
    finally:
        os.kill(process.proc.pid, signal.SIGCONT)


@contextmanager
def frozen_sim(c):
    """A sim that answers the warm-up, then is SIGSTOPped with instruction A's first action (go
    forward) unanswered; the sim is killed when the block ends."""
    with sim_process() as sim:
        c.wait_ready(TIMEOUT)
        seq = warm_up(c)
        os.kill(sim.proc.pid, signal.SIGSTOP)
        first_action_of(c, 'go forward', 'A', min_seq=seq)
        yield sim
        sim.proc.kill()
        sim.proc.wait()


@contextmanager
def waiting_on_a(c, sim, seq):
    """Pause ``sim`` and send instruction A (go forward, after the reset ``seq``): in the block,
    A's first action is on /action and unanswered, so the planner is busy with A."""
    with paused(sim):
        first_action_of(c, 'go forward', 'A', min_seq=seq)
        yield


class PlannerParameters:
    """The planner's parameter services, called by a real rclpy AsyncParameterClient of client ``c``."""

    def __init__(self, c):
        self.c, self.client = c, AsyncParameterClient(c, 'planner')
        c.spin_until(self.client.services_are_ready, 'planner parameter services', TIMEOUT)

    def set(self, **values):
        """Set parameters one by one (set_parameters; None unsets): {name: (successful, reason)}."""
        future = self.client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        results = self.c.call(future, 'set_parameters response', TIMEOUT).results
        return {k: (r.successful, r.reason) for k, r in zip(values, results)}

    def set_atomically(self, **values):
        """Set parameters in one atomic call (set_parameters_atomically): (successful, reason)."""
        future = self.client.set_parameters_atomically([Parameter(k, value=v) for k, v in values.items()])
        result = self.c.call(future, 'set_parameters_atomically response', TIMEOUT).result
        return result.successful, result.reason

    def get(self, *names):
        """{name: value} of the planner's parameters ``names``."""
        values = self.c.call(self.client.get_parameters(list(names)), 'get_parameters response', TIMEOUT)
        return {name: parameter_value_to_python(v) for name, v in zip(names, values.values)}

    def describe(self, *names):
        """{name: ParameterDescriptor} of the planner's parameters ``names``."""
        found = self.c.call(self.client.describe_parameters(list(names)), 'describe_parameters response',
                            TIMEOUT)
        return {d.name: d for d in found.descriptors}


def only_one_sim(c):
    """Wait until the graph holds one sim: a SIGKILLed sim's participant lingers until its DDS
    lease ends (about 20 s), and a planner may still count it as a listener on /action."""
    c.spin_until(lambda: c.get_node_names().count('sim') == 1 and c.count_subscribers('action') == 2,
                 'one sim in the graph (/action: the sim and this client)', TIMEOUT)


def first_action_of(c, text, ident, **kwargs):
    """Send an instruction and wait until its first action is on /action (the run is underway)."""
    seen = len(c.actions)
    c.send(text, ident, **kwargs)
    c.spin_until(lambda: len(c.actions) > seen, f'first action of {ident}', TIMEOUT)


def cdr_string(raw):
    """A serialized std_msgs/String holding ``raw`` bytes as they are (not necessarily UTF-8)."""
    return b'\x00\x01\x00\x00' + (len(raw) + 1).to_bytes(4, 'little') + raw + b'\x00'
