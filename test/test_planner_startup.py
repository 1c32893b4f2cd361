"""Bad planner parameters: a one-line reason on stderr and exit status 1, no traceback."""
import subprocess
import time

import pytest
from conftest import REPO
from helpers.graph import PLANNER, planner_process
from helpers.models import walker


@pytest.mark.parametrize('param, reason', [
    ('decode:=sample', "decode must be one of greedy, beam, not 'sample'"),
    ('busy_policy:=drop', "busy_policy must be one of queue, preempt, reject, not 'drop'"),
    ('queue_size:=-1', 'Parameter queue_size out of range. Min: 0, Max: 1000, value: -1'),
    ('threads:=0', 'Parameter threads out of range. Min: 1, Max: 64, value: 0'),
    ('world:=nowhere', "unknown world 'nowhere'"),
    ('observation_timeout:=3', "expecting type 'DOUBLE'"),
    ('model:=/nonexistent', 'model folder /nonexistent does not exist; set the model parameter'),
])
def test_bad_parameters_exit_with_the_reason(param, reason):
    done = subprocess.run(PLANNER + ['--ros-args', '-p', f'model:={walker()}', '-p', param],
                          capture_output=True, text=True, timeout=120, cwd=REPO)
    assert done.returncode == 1
    assert done.stderr.startswith('planner: ') and reason in done.stderr
    assert len(done.stderr.splitlines()) == 1


def test_the_ready_line_says_which_maps_the_model_was_trained_on():
    for model, said in ((REPO / 'models' / 'default', 'trained on all three maps (grid, jelly, l; '
                         'protocol default): no map is held out; for a map the model never saw use '
                         'model:=models/vdev/<map>'),
                        (REPO / 'models' / 'vdev' / 'l', 'trained on grid and jelly; map l held out')):
        with planner_process(model) as planner:
            deadline = time.monotonic() + 120
            while 'ready:' not in planner.output() and time.monotonic() < deadline:
                time.sleep(0.2)
            [ready] = [line for line in planner.output().splitlines() if 'ready:' in line]
        assert said in ready
