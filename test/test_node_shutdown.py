"""Nodes end on Ctrl-C and SIGTERM whenever the signal comes, and spin() outlasts no shutdown."""
import linecache
import random
import signal
import sys
import threading
import time

import pytest
import rclpy
from helpers.graph import PLANNER
from helpers.models import walker
from helpers.processes import RECORDER, SIM, STOP_TIMEOUT, sim_process

from law_nav_sim import node_main


def waiting(thread):
    """Whether ``thread`` is inside an executor's wait for work (rclpy's wait set)."""
    frame = sys._current_frames().get(thread.ident)
    while frame is not None:
        if frame.f_code.co_name == '_wait_for_ready_callbacks' and \
                'wait_set.wait(' in linecache.getline(frame.f_code.co_filename, frame.f_lineno):
            return True
        frame = frame.f_back
    return False


def test_spin_ends_on_a_shutdown_that_wakes_nothing():
    """rclpy's signal handler shuts the context down without waking the executor (it wakes it
    just before): with rclpy.spin an idle node then waits for ever; node_main.spin returns."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('idle', context=context)   # no timer, no subscription: no work at all
    spinning = threading.Thread(target=node_main.spin, args=(node,), daemon=True)
    spinning.start()
    deadline = time.monotonic() + 60
    while not waiting(spinning):   # until the executor waits for work
        assert spinning.is_alive() and time.monotonic() < deadline
    with context.handle:
        context.handle.shutdown()     # as the signal handler does: no on_shutdown callback runs
    spinning.join(10 * node_main.WAKE)
    alive = spinning.is_alive()
    node.destroy_node()
    context.try_shutdown()
    assert not alive


def ready(process, line, timeout=120):
    deadline = time.monotonic() + timeout
    while line not in process.output():
        assert process.proc.poll() is None, process.output()
        assert time.monotonic() < deadline, process.output()
        time.sleep(0.05)


ROUNDS = {'recorder': 10, 'sim': 4, 'planner': 2}


@pytest.mark.parametrize('kind', ROUNDS)
def test_a_node_signalled_at_a_random_moment_exits_0(kind, tmp_path):
    """N rounds: start the node, wait for its ready line, then 0-1 s, send SIGINT or SIGTERM, in
    some rounds two or three of them; it exits 0 within STOP_TIMEOUT, with no traceback. Before
    the fixes an idle recorder hung once in 60 rounds, a planner signalled just after its ready
    line exited 1 (RCLError from the lifecycle transition), and a second signal could land in the
    teardown as a KeyboardInterrupt traceback."""
    rng = random.Random(kind)
    command, params, line = {
        'recorder': (RECORDER, ['storage:=sqlite3'], 'recording'),
        'sim': (SIM, [], 'ready'),
        'planner': (PLANNER, [f'model:={walker()}'], 'ready')}[kind]
    for i in range(ROUNDS[kind]):
        extra = [f'bag:={tmp_path / str(i)}'] if kind == 'recorder' else []
        with sim_process(*params, *extra, command=command) as node:
            ready(node, line)   # (the planner logs it just before its last start-up step)
            time.sleep(rng.choice([0, rng.uniform(0, 0.2), rng.uniform(0, 1)]))
            sig = rng.choice([signal.SIGINT, signal.SIGTERM])
            started = time.monotonic()
            for _ in range(rng.choice([0, 0, 1, 2])):   # Ctrl-C pressed again while it stops
                node.proc.send_signal(sig)
                time.sleep(rng.uniform(0, 0.05))
            status = node.interrupt(sig)
            took = time.monotonic() - started
            assert status == 0 and took < STOP_TIMEOUT, \
                f'round {i}: {sig.name} -> {status} after {took:.1f} s\n{node.output()[-3000:]}'
            assert 'Traceback' not in node.output(), node.output()[-3000:]
