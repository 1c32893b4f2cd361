"""Starting and stopping the sim process: launch parameters, bad ones, Ctrl-C and SIGTERM."""
import signal
import subprocess

import pytest
import rclpy
from helpers.processes import SIM, sim_process
from rclpy.context import Context

from law_nav_sim.client import SimClient, connect


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_launch_parameters_and_clean_shutdown(sig):
    with sim_process('world:=demo', 'start:=[3,2,270]') as sim:
        with connect('law_nav_startup') as client:
            obs = client.observation
            assert (obs['seq'], obs['episode'], obs['result']) == (1, 1, 'reset')
            assert obs['pose'] == {'x': 3, 'y': 2, 'heading': 270}
            assert client.act('forward')['pose'] == {'x': 2, 'y': 2, 'heading': 270}
        assert sim.interrupt(sig) == 0
        assert 'Traceback' not in sim.output() and 'ready: world demo' in sim.output()


@pytest.mark.parametrize('params, message', [
    (['world:=nowhere'], 'unknown world'),
    (['start:=[9,9,0]'], 'not a node'),
    (['start:=[0.5,0.0,90.0]'], 'start'),
])
def test_bad_launch_parameters_exit_with_a_message(params, message):
    args = [a for p in params for a in ('-p', p)]
    done = subprocess.run(SIM + ['--ros-args'] + args, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1
    assert message in done.stderr and 'Traceback' not in done.stderr + done.stdout


def test_parameters_set_at_once_on_a_sim_killed_and_restarted():
    """Three times: kill -9 the sim, start another and at once set its start (its killed
    predecessor's parameter services still look ready), then reset it."""
    context = Context()
    rclpy.init(context=context)
    try:
        c = SimClient('law_nav_test_restarts', context=context)
        for _ in range(3):
            with sim_process('world:=demo') as sim:
                c.observation = None   # this sim's latched observation, not the last one's
                [result] = c.set_parameters(start=[3, 2, 0])
                c.wait_ready()
                assert result.successful and c.reset().success, sim.output()
                assert c.observation['pose'] == {'x': 3, 'y': 2, 'heading': 0}
                sim.proc.kill()
                sim.proc.wait()
    finally:
        rclpy.try_shutdown(context=context)
