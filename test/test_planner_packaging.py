"""The installed planner (colcon build, ros2 run resolution) loads the installed models/default."""
import sys
from pathlib import Path

from helpers.graph import AT_WALL, TIMEOUT, WALK, client
from helpers.models import save_walker
from helpers.processes import copy_source, run, sim_process


def sourced_env(workspace):
    """The environment after ``source install/setup.bash`` in ``workspace``."""
    out = run(['bash', '-c', 'source install/setup.bash && env -0'], cwd=workspace)
    return dict(kv.split('=', 1) for kv in out.split('\0') if '=' in kv)


def test_installed_planner_uses_the_installed_default_model(tmp_path):
    source = copy_source(tmp_path / 'src' / 'law_nav')
    save_walker(source / 'models' / 'default')
    run([str(Path(sys.prefix) / 'bin' / 'colcon'), 'build', '--base-paths', 'src'], cwd=tmp_path)
    install = tmp_path / 'install' / 'law_nav'
    planner = install / 'lib' / 'law_nav' / 'planner'
    installed_model = install / 'share' / 'law_nav' / 'models' / 'default'
    assert planner.is_file() and (installed_model / 'member-00.pt').is_file()
    # the walker walks step by step: greedy
    installed = sim_process('decode:=greedy', command=[str(planner)], env=sourced_env(tmp_path))
    with sim_process(), installed as node, client() as c:
        out = c.instruct('go forward', TIMEOUT)
        assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)
        assert f'ready: model {installed_model} (2 members, ' in node.output()
