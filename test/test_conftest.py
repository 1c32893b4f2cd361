"""The test set-up itself: corpus skips are visible, CI fails on a skip, a wrong LAW_NAV_DATA is an
error, and concurrent pytest processes never share a ROS domain."""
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
