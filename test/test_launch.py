"""launch/law_nav.launch.py, checked statically (the launch packages are not installable here), and
``law-nav up``, its runnable equivalent, over real DDS."""
import ast
import os
import signal
import subprocess
import time

import pytest
from conftest import REPO
from helpers.graph import AT_WALL, TIMEOUT, WALK, client
from helpers.models import walker
from helpers.processes import LAW_NAV

from law_nav import up
from law_nav.ros.planner_node import parameters
from law_nav.ros.processes import die_with_parent
from law_nav_sim.interface import DEFAULT_START, DEFAULT_WORLD
from law_nav_sim.sim_node import PARAMETERS

LAUNCH = REPO / 'launch' / 'law_nav.launch.py'
UP = [*LAW_NAV, 'up']


def literal(tree, name):
    """The value of the module-level assignment ``name = <literal>`` in ``tree``."""
    [node] = [n for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == name]
    return ast.literal_eval(node.value)


def calls(tree, name):
    """Every call of ``name(...)`` in ``tree``."""
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, 'id', '') == name]


def keywords(call):
    return {k.arg: k.value for k in call.keywords}


def test_the_launch_file_names_existing_executables_parameters_and_arguments():
    tree = ast.parse(LAUNCH.read_text())
    arguments = {name: default for name, default, _ in literal(tree, 'ARGUMENTS')}
    nodes = literal(ast.parse((REPO / 'setup.py').read_text()), 'NODES')
    declared = {'sim': set(PARAMETERS), 'planner': set(parameters())}
    started = {}
    for call in calls(tree, 'Node'):
        kw = keywords(call)
        package, executable = ast.literal_eval(kw['package']), ast.literal_eval(kw['executable'])
        started[executable] = package
        if package != 'law_nav':
            continue
        assert executable in nodes
        [params] = kw['parameters'].elts
        names = {ast.literal_eval(k) for k in params.keys}
        assert names and names <= declared[executable], (executable, names)
        for value in params.values:   # every value is one of the launch arguments
            assert value.func.id == 'arg' and ast.literal_eval(value.args[0]) in arguments
    assert started == {'sim': 'law_nav', 'planner': 'law_nav', 'rviz2': 'rviz2'}
    used = {ast.literal_eval(c.args[0]) for c in calls(tree, 'arg') if c.args}
    assert used == set(arguments)
    assert (arguments['world'], ast.literal_eval(arguments['start'])) == (DEFAULT_WORLD, DEFAULT_START)
    assert arguments['model'] == '' and arguments['autostart'] == 'true'
    share = ast.parse((REPO / 'setup.py').read_text())   # installed as data
    assert 'launch/law_nav.launch.py' in ast.unparse(share)


def test_law_nav_up_takes_the_launch_arguments():
    tree = ast.parse(LAUNCH.read_text())
    arguments = {name for name, _, _ in literal(tree, 'ARGUMENTS')} - {'rviz'}   # no RViz here
    help_text = subprocess.run(UP + ['--help'], capture_output=True, text=True, timeout=60,
                               cwd=REPO).stdout
    assert all(f'--{name}' in help_text for name in arguments)
    assert up.__doc__.split('\n')[0].replace('``', '') in help_text   # --help shows no reST back-ticks


def kill_group(proc):
    """Kill what is left of ``proc``'s process group: a failed test leaves no node in the graph."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait()


def ignoring_ctrl_c():
    """Start as a background job of a shell without job control does: SIGINT ignored (SIG_IGN)."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize('inherited', ['default', 'ignored'])
def test_law_nav_up_runs_the_sim_and_the_planner_until_ctrl_c(inherited):
    proc = subprocess.Popen(UP + ['--model', str(walker()), '--start', '0', '0', '90'], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True,
                            preexec_fn=ignoring_ctrl_c if inherited == 'ignored' else die_with_parent)
    try:
        with client() as c:
            out = c.instruct('go forward', TIMEOUT)
            assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)
            proc.send_signal(signal.SIGINT)
            assert proc.wait(TIMEOUT) == 0
            c.spin_until(lambda: not {'sim', 'planner'} & set(c.get_node_names()),
                         'both nodes gone from the graph', TIMEOUT)
        output = proc.stdout.read()
        assert 'Traceback' not in output and 'ready: world demo' in output and 'active' in output
    finally:
        kill_group(proc)


def test_a_second_ctrl_c_while_up_stops_the_nodes_prints_no_traceback():
    """Ctrl-C twice in a terminal: SIGINT to the whole foreground group (up and both nodes), twice."""
    proc = subprocess.Popen(UP + ['--model', str(walker())], cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=die_with_parent)
    try:
        with client() as c:
            for _ in range(2):
                os.killpg(proc.pid, signal.SIGINT)
                time.sleep(0.05)
            assert proc.wait(TIMEOUT) == 0
            c.spin_until(lambda: not {'sim', 'planner'} & set(c.get_node_names()),
                         'both nodes gone from the graph', TIMEOUT)
        output = proc.stdout.read()
        assert 'Traceback' not in output and 'KeyboardInterrupt' not in output, output
    finally:
        kill_group(proc)


def test_law_nav_up_stops_when_a_node_exits():
    done = subprocess.run(UP + ['--world', 'nowhere', '--model', str(walker())], cwd=REPO,
                          capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 1
    assert "the sim exited with status 1" in done.stderr and "unknown world 'nowhere'" in done.stderr
