"""Shared test set-up: a ROS domain of its own for every test, localhost discovery, a log dir,
and the SAIL corpus check (a missing corpus skips visibly; CI fails on any skip)."""
import fcntl
import json
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='law_nav_roslog_'))
CORPUS_SET = 'LAW_NAV_DATA' in os.environ   # set by the user: it must be the corpus
os.environ.setdefault('LAW_NAV_DATA', str(REPO.parent / 'shared' / 'sail'))
os.environ['LAW_NAV_DATA'] = str(Path(os.environ['LAW_NAV_DATA']).resolve())
os.environ['AMENT_PREFIX_PATH'] = os.environ.get('AMENT_PREFIX_PATH', sys.prefix)

CORPUS = Path(os.environ['LAW_NAV_DATA'])
CORPUS_FILES = ('maps/chen_mooney/map-grid.xml', 'maps/chen_mooney/map-jelly.xml',
                'maps/chen_mooney/map-l.xml', 'instructions/chen_mooney')
MISSING = [f for f in CORPUS_FILES if not (CORPUS / f).exists()]
CORPUS_REASON = f'needs the SAIL corpus: {", ".join(MISSING)} not found in {CORPUS} (set LAW_NAV_DATA)'
needs_corpus = pytest.mark.skipif(bool(MISSING), reason=CORPUS_REASON)

# -- ROS domains ---------------------------------------------------------------------------------
# Every test gets a ROS domain no other test is using, in this pytest process or any other one on
# the machine: a lease in a shared state file, taken under an exclusive file lock. Domains are
# handed out round-robin (a counter in the same file), so a domain comes back only after all the
# others were used: a killed process's stale DDS participant has long expired by then.
DOMAINS = range(1, 101)   # 0 is everyone's default; 1-100 keep DDS ports below the ephemeral range
DOMAIN_STATE = Path(tempfile.gettempdir()) / 'law_nav_test_domains.json'
DOMAIN_LOCK = Path(tempfile.gettempdir()) / 'law_nav_test_domains.lock'


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # someone else's process: alive
        pass
    return True


@contextmanager
def _domain_state():
    """The shared {next, leases: {domain: pid}} state, read and written under the file lock."""
    fd = os.open(DOMAIN_LOCK, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            state = json.loads(DOMAIN_STATE.read_text())
        except (OSError, ValueError):
            state = {}
        state.setdefault('next', DOMAINS[0])
        state.setdefault('leases', {})
        yield state
        tmp = DOMAIN_STATE.with_suffix(f'.{os.getpid()}.tmp')
        tmp.write_text(json.dumps(state))
        tmp.replace(DOMAIN_STATE)
    finally:
        os.close(fd)


def lease_domain():
    """Take the next domain that no living process holds; return it."""
    with _domain_state() as state:
        leases = state['leases']
        start = state['next'] if state['next'] in DOMAINS else DOMAINS[0]
        order = [d for d in DOMAINS if d >= start] + [d for d in DOMAINS if d < start]
        for domain in order:
            holder = leases.get(str(domain))
            if holder is None or not _alive(holder):
                leases[str(domain)] = os.getpid()
                state['next'] = domain + 1
                return domain
    raise RuntimeError(f'all ROS domains {DOMAINS.start}-{DOMAINS.stop - 1} are leased ({DOMAIN_STATE})')


def release_domain(domain):
    with _domain_state() as state:
        if state['leases'].get(str(domain)) == os.getpid():
            del state['leases'][str(domain)]


@contextmanager
def ros_domain():
    """Set ROS_DOMAIN_ID to a leased domain of its own (children inherit it); restore it after."""
    domain, before = lease_domain(), os.environ.get('ROS_DOMAIN_ID')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    try:
        yield domain
    finally:
        if before is None:
            os.environ.pop('ROS_DOMAIN_ID', None)
        else:
            os.environ['ROS_DOMAIN_ID'] = before
        release_domain(domain)


@pytest.fixture(scope='module')
def module_domain():
    """One domain for a module whose tests share a graph (a module-scoped fixture needs this)."""
    with ros_domain() as domain:
        yield domain


@pytest.fixture(autouse=True)
def domain(request):
    """This test's ROS domain: its own, or its module's if it uses a module-scoped graph."""
    if 'module_domain' in request.fixturenames:
        yield request.getfixturevalue('module_domain')
        return
    with ros_domain() as leased:
        yield leased


# -- the ROS tests: every module that starts nodes and talks to them over DDS (`pytest -m ros`) --------
# (test_conftest checks the list against what each module's code starts)
ROS_MODULES = {'test_sim_node', 'test_sim_promises', 'test_sim_startup', 'test_sim_rviz', 'test_msg_docs',
               'test_planner_live', 'test_planner_inputs', 'test_planner_reading', 'test_planner_docs',
               'test_planner_reset', 'test_planner_demo', 'test_planner_lifecycle', 'test_planner_mandarin',
               'test_planner_startup', 'test_planner_packaging', 'test_packaging', 'test_bag_recorder',
               'test_bag_record', 'test_node_shutdown', 'test_soak', 'test_launch', 'test_discovery_server',
               'test_bench_planner', 'test_planner_parameters', 'test_follow_action', 'test_sim_tf'}


def pytest_configure(config):
    config.addinivalue_line('markers', 'ros: starts nodes and talks to them over real DDS')


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.module.__name__ in ROS_MODULES:
            item.add_marker(pytest.mark.ros)


# -- skips -----------------------------------------------------------------------------------------
def no_skips():
    """CI (CI=true) and LAW_NAV_NO_SKIPS=1 runs must not skip anything."""
    return os.environ.get('CI', '').lower() in ('true', '1') or os.environ.get('LAW_NAV_NO_SKIPS') == '1'


def pytest_sessionstart(session):
    if MISSING and CORPUS_SET:
        raise pytest.UsageError(f'LAW_NAV_DATA={CORPUS} is not the SAIL corpus: '
                                f'{", ".join(MISSING)} missing')


def pytest_terminal_summary(terminalreporter):
    skipped = terminalreporter.stats.get('skipped', [])
    if skipped:
        reasons = sorted({(str(r.longrepr[2]) if isinstance(r.longrepr, tuple) else str(r.longrepr))
                          .removeprefix('Skipped: ') for r in skipped})
        terminalreporter.write_line(f'{len(skipped)} tests skipped: ' + '; '.join(reasons),
                                    yellow=True, bold=True)
        if no_skips():
            terminalreporter.write_line('FAILED: skipped tests are not allowed here (CI=true or '
                                        'LAW_NAV_NO_SKIPS=1)', red=True, bold=True)


def pytest_sessionfinish(session, exitstatus):
    reporter = session.config.pluginmanager.get_plugin('terminalreporter')
    if no_skips() and reporter is not None and reporter.stats.get('skipped') and exitstatus == 0:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
