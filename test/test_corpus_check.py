"""``law-nav corpus check`` on the real corpus and on broken copies of it."""
import json
import os
import shutil
import subprocess
import sys

from conftest import REPO, needs_corpus
from helpers.processes import LAW_NAV, copy_source

from law_nav_sim.world import CORPUS_WORLDS, DEMO_WORLD

CHECK = [*LAW_NAV, 'corpus', 'check']


def check(data, *args):
    env = dict(os.environ, LAW_NAV_DATA=str(data))
    return subprocess.run(CHECK + list(args), capture_output=True, text=True, timeout=120, cwd=REPO,
                          env=env)


@needs_corpus
def test_the_corpus_is_complete():
    done = check(os.environ['LAW_NAV_DATA'], '--json')
    assert done.returncode == 0, done.stdout
    report = json.loads(done.stdout)
    assert report['usable'] and all(f['ok'] for f in report['files'])
    counts = {f['path'].rsplit('/', 1)[1]: f['what'] for f in report['files']}
    assert counts['SingleSentence.xml'] == '3,237 examples' and counts['Paragraph.xml'] == '706 examples'


def test_a_broken_corpus_says_exactly_what_is_missing(tmp_path):
    done = check(tmp_path / 'nowhere')
    assert done.returncode == 1 and f'{tmp_path / "nowhere"}: folder does not exist' in done.stdout
    maps = tmp_path / 'maps' / 'chen_mooney'
    maps.mkdir(parents=True)
    for name, file in CORPUS_WORLDS.items():
        if name != 'jelly':
            shutil.copy(DEMO_WORLD, maps / file)
    instructions = tmp_path / 'instructions' / 'chen_mooney'
    instructions.mkdir(parents=True)
    (instructions / 'SingleSentence.xml').write_text('<examples><example/><example/></examples>')
    done = check(tmp_path)
    assert done.returncode == 1
    lines = done.stdout.splitlines()
    assert lines[0] == f'SAIL corpus in {tmp_path}:'
    assert '  FAIL  maps/chen_mooney/map-jelly.xml: missing' in lines
    assert '  ok    maps/chen_mooney/map-grid.xml: map grid: 12 intersections, 13 halls' in lines
    assert '  FAIL  instructions/chen_mooney/SingleSentence.xml: 2 examples, expected 3,237' in lines
    assert '  FAIL  instructions/chen_mooney/Paragraph.xml: missing' in lines
    assert '  skip  instructions/chen_mooney/Paragraph_Mandarin.xml: missing (optional: only --lang zh ' \
        'needs it)' in lines
    assert lines[-1].startswith('not usable: see README.md')


LOAD = ('import sys\nfrom law_nav_sim.world import WorldError, data_root, load_world\nprint(data_root())\n'
        'try:\n    print(len(load_world("grid").items))\nexcept WorldError as e:\n    sys.exit(str(e))\n')


def without_corpus_setting(**extra):
    env = {k: v for k, v in os.environ.items() if k != 'LAW_NAV_DATA'}
    return {**env, **extra}


def test_the_default_corpus_is_found_from_the_checkout_not_the_working_directory(tmp_path):
    """A copy of the checkout with a corpus of one map (the demo world as grid) beside it, and a
    decoy ../shared/sail beside the working directory: the one beside the checkout is read, from
    anywhere, whatever corpus this machine has."""
    checkout = copy_source(tmp_path / 'checkout')
    beside = tmp_path / 'shared' / 'sail'
    (beside / 'maps' / 'chen_mooney').mkdir(parents=True)
    shutil.copy(DEMO_WORLD, beside / 'maps' / 'chen_mooney' / CORPUS_WORLDS['grid'])
    (tmp_path / 'away' / 'shared' / 'sail' / 'maps').mkdir(parents=True)   # the decoy, cwd-relative
    cwd = tmp_path / 'away' / 'elsewhere'
    cwd.mkdir()
    env = without_corpus_setting(PYTHONPATH=str(checkout))
    done = subprocess.run([sys.executable, '-c', LOAD], capture_output=True, text=True, timeout=120,
                          cwd=cwd, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [str(beside), '12']   # the demo world's nodes
    checked = subprocess.run(CHECK + ['--json'], capture_output=True, text=True, timeout=120,
                             cwd=cwd, env=env)
    report = json.loads(checked.stdout)
    assert report['folder'] == str(beside) and not report['usable']   # one map is not a corpus
    assert [f['ok'] for f in report['files'] if f['path'].endswith('map-grid.xml')] == [True]


def test_an_installed_copy_has_no_default_corpus_and_says_to_set_law_nav_data(tmp_path):
    """The packages as an install lays them out (site-packages: no package.xml beside them), with a
    ../shared/sail that would be the checkout's default: it is not read, and the error says what to do."""
    site = tmp_path / 'lib' / 'python3.11' / 'site-packages'
    shutil.copytree(REPO / 'law_nav_sim', site / 'law_nav_sim', ignore=shutil.ignore_patterns('__pycache__'))
    (tmp_path / 'lib' / 'python3.11' / 'shared' / 'sail' / 'maps').mkdir(parents=True)   # not a default
    load = ('import sys\nfrom law_nav_sim.world import WorldError, load_world\n'
            'try:\n    load_world("grid")\nexcept WorldError as e:\n    sys.exit(str(e))\n')
    done = subprocess.run([sys.executable, '-c', load], capture_output=True, text=True, timeout=120,
                          cwd=tmp_path, env=without_corpus_setting(PYTHONPATH=str(site)))
    assert done.returncode == 1 and done.stdout == ''
    assert done.stderr.strip() == (
        'no SAIL corpus: LAW_NAV_DATA is not set, and an installed law_nav has no default corpus. '
        'Point LAW_NAV_DATA at the folder that holds maps/chen_mooney/ and instructions/chen_mooney/; '
        '`law-nav corpus check` lists what is missing, README.md says where to get it.')
