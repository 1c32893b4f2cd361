"""The test set-up itself: corpus skips are visible, CI fails on a skip, a wrong LAW_NAV_DATA is an
error, concurrent pytest processes never share a ROS domain, and the ros marker is where nodes start."""
import ast
import os
import shutil
import subprocess
import sys
import textwrap

import conftest
import pytest
from conftest import REPO
from helpers.processes import copy_source

NEEDS = textwrap.dedent('''
    import os
    from conftest import needs_corpus

    @needs_corpus
    def test_needs_the_corpus():
        pass

    def test_domain(domain):
        assert os.environ['ROS_DOMAIN_ID'] == str(domain)
''')


@pytest.fixture
def project(tmp_path):
    """A copy of conftest.py with one corpus test, in a folder with no ../shared/sail beside it."""
    folder = tmp_path / 'project'
    (folder / 'test').mkdir(parents=True)
    shutil.copy(REPO / 'test' / 'conftest.py', folder / 'test')
    (folder / 'test' / 'test_it.py').write_text(NEEDS)
    return folder


def pytest_in(folder, *tests, **env):
    """Run pytest on ``tests`` (default: all) in ``folder``, with no corpus setting but ``env``'s."""
    base = {k: v for k, v in os.environ.items() if k not in ('CI', 'LAW_NAV_DATA', 'LAW_NAV_NO_SKIPS')}
    return subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           *(tests or ['test'])], cwd=folder, env={**base, **env}, capture_output=True,
                          text=True, timeout=300)


def test_a_missing_corpus_skips_with_one_visible_reason(project):
    done = pytest_in(project)
    assert done.returncode == 0, done.stdout
    assert '1 passed, 1 skipped' in done.stdout
    assert '1 tests skipped: needs the SAIL corpus: maps/chen_mooney/map-grid.xml' in done.stdout
    assert f'not found in {project.parent / "shared" / "sail"} (set LAW_NAV_DATA)' in done.stdout


@pytest.mark.parametrize('env', [{'CI': 'true'}, {'LAW_NAV_NO_SKIPS': '1'}])
def test_ci_fails_when_anything_skips(project, env):
    done = pytest_in(project, **env)
    assert done.returncode == 1, done.stdout
    assert 'FAILED: skipped tests are not allowed here' in done.stdout


def test_tests_that_train_on_the_corpus_skip_without_it(tmp_path):
    """A checkout with no ../shared/sail beside it: the Mandarin demo test, which trains a tiny
    model on the corpus first, skips with the corpus reason instead of failing."""
    checkout = copy_source(tmp_path / 'checkout')
    shutil.copytree(REPO / 'test', checkout / 'test', ignore=shutil.ignore_patterns('__pycache__'))
    done = pytest_in(checkout, 'test/test_planner_demo.py::test_demo_follows_mandarin_with_a_mandarin_model',
                     PYTHONPATH=str(checkout))
    assert done.returncode == 0 and '1 skipped' in done.stdout, done.stdout
    assert 'needs the SAIL corpus: maps/chen_mooney/map-grid.xml' in done.stdout


def test_a_wrong_law_nav_data_is_an_error(project, tmp_path):
    done = pytest_in(project, LAW_NAV_DATA=str(tmp_path))
    assert done.returncode == pytest.ExitCode.USAGE_ERROR
    assert f'LAW_NAV_DATA={tmp_path} is not the SAIL corpus' in done.stderr + done.stdout


def test_a_corpus_is_here_and_every_test_has_a_domain_of_its_own(domain):
    assert not conftest.MISSING, conftest.CORPUS_REASON   # this checkout runs next to the corpus
    assert os.environ['ROS_DOMAIN_ID'] == str(domain) and domain in conftest.DOMAINS


def test_concurrent_leases_never_share_a_domain():
    """Four processes take and hold 10 domains each at the same time: 40 distinct domains."""
    script = textwrap.dedent('''
        import sys, time
        sys.path.insert(0, sys.argv[1])
        import conftest
        taken = [conftest.lease_domain() for _ in range(10)]
        print(' '.join(map(str, taken)), flush=True)
        sys.stdin.read()   # hold the leases until told to go
    ''')
    procs = [subprocess.Popen([sys.executable, '-c', script, str(REPO / 'test')], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) for _ in range(4)]
    taken = [int(d) for p in procs for d in p.stdout.readline().split()]
    for p in procs:
        p.communicate('')
    assert len(taken) == 40 and len(set(taken)) == 40
    mine = conftest.lease_domain()   # the holders have exited: their leases are free again
    conftest.release_domain(mine)


# What starts nodes: the helpers that run a sim, a planner or a recorder (or the soak's whole stack,
# or the benchmark's sim and planner), and the law-nav commands that start them (LAW_NAV followed by
# the command's name).
NODE_HELPERS = {'sim_process', 'planner_process', 'running', 'frozen_sim', 'SIM', 'PLANNER', 'RECORDER',
                'reliability', 'bench_planner', 'PlannerNode'}
NODE_COMMANDS = {'demo', 'record', 'up', 'soak', 'bench-planner'}


def command(node):
    """The names and strings of a list or a ``X + [...]`` expression, in order: [LAW_NAV, 'demo', ...]."""
    if isinstance(node, ast.BinOp) and isinstance(node.right, ast.List):
        items = [node.left, *node.right.elts]
    elif isinstance(node, ast.List):
        items = node.elts
    else:
        return []
    items = [e.value if isinstance(e, ast.Starred) else e for e in items]
    return [e.id if isinstance(e, ast.Name) else getattr(e, 'value', None) for e in items]


def starts_nodes(tree):
    """Whether a test module's syntax tree uses a node helper or runs a law-nav command that starts nodes."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id in NODE_HELPERS or \
                isinstance(node, ast.Attribute) and node.attr in NODE_HELPERS:
            return True
        words = command(node)
        if any(a == 'LAW_NAV' and b in NODE_COMMANDS for a, b in zip(words, words[1:])):
            return True
    return False


def test_the_ros_marker_is_on_every_module_that_starts_nodes_and_only_there():
    found = {path.stem for path in (REPO / 'test').glob('test_*.py')
             if starts_nodes(ast.parse(path.read_text()))}
    assert found == conftest.ROS_MODULES
    lines = ['DEMO = [*LAW_NAV, "demo"]', 'run(LAW_NAV + ["record", "--bag"])', 'run([*LAW_NAV, "score"])',
             'with graph.running(walker()) as (sim, planner, c): pass', 'corpus.world("demo")']
    assert [starts_nodes(ast.parse(line)) for line in lines] == [True, True, False, True, False]
