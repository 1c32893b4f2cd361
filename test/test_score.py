"""``law-nav score`` on hand-made bags: which episode of an example counts (msg_docs/bag.md).

An episode is finished when its outcome is ``stopped`` or ``max_steps``; each example is scored on
its first finished episode, and the examples without one are named on stderr.
"""
import json
import subprocess

import pytest
from conftest import REPO, needs_corpus
from helpers.bags import GOAL, MISS, episode, outcome, runs
from helpers.processes import LAW_NAV

from law_nav import score

pytestmark = needs_corpus   # scoring looks the examples up in the corpus by id

FIRST, SECOND, THIRD = (episode('2-1', run) for run in (1, 2, 3))


@pytest.mark.parametrize('status', ['timeout', 'preempted', 'rejected'])
def test_an_episode_that_did_not_finish_is_never_scored(tmp_path, status):
    """It ended at the goal, the finished one after it did not: the example is a miss."""
    path = runs(tmp_path / 'bag', (FIRST, outcome(FIRST, status, GOAL)),
                (SECOND, outcome(SECOND, 'stopped', MISS)))
    report, rows, unfinished = score.score(path)
    assert (report['n'], report['accuracy'], unfinished) == (1, 0.0, [])
    assert [(r['id'], r['status'], r['final_pose']) for r in rows] == [('2-1', 'stopped', [1, 0, 90])]
    alone = runs(tmp_path / 'alone', (FIRST, outcome(FIRST, status, GOAL)))
    report, rows, unfinished = score.score(alone)
    assert (report['n'], rows, unfinished) == (0, [], ['2-1'])


@pytest.mark.parametrize('first, then, accuracy', [
    (('stopped', MISS), ('stopped', GOAL), 0.0),
    (('stopped', GOAL), ('stopped', MISS), 1.0),
    (('max_steps', MISS), ('stopped', GOAL), 0.0),
    (('max_steps', GOAL), ('stopped', MISS), 1.0),
])
def test_the_first_finished_episode_of_an_example_is_the_one_scored(tmp_path, first, then, accuracy):
    path = runs(tmp_path / 'bag', (FIRST, outcome(FIRST, 'timeout', MISS)),
                (SECOND, outcome(SECOND, *first)), (THIRD, outcome(THIRD, *then)))
    report, rows, unfinished = score.score(path)
    assert (report['n'], report['accuracy'], unfinished) == (1, accuracy, [])
    assert [(r['status'], r['final_pose']) for r in rows] == \
        [(first[0], [first[1]['x'], first[1]['y'], first[1]['heading']])]


def test_score_names_the_unfinished_examples_on_stderr(tmp_path):
    """2-1 finished; 2-2 timed out and 2-3 has no outcome (its recording was killed)."""
    timed_out, killed = episode('2-2'), episode('2-3')
    path = runs(tmp_path / 'bag', (FIRST, outcome(FIRST, 'stopped', GOAL)),
                (timed_out, outcome(timed_out, 'timeout', GOAL)), (killed, None))
    done = subprocess.run([*LAW_NAV, 'score', str(path), '--json'], capture_output=True, text=True,
                          timeout=120, cwd=REPO)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert (report['n'], report['accuracy']) == (1, 1.0)
    [line] = [line for line in done.stderr.splitlines() if '2-2' in line]
    assert line.split(':')[0] == 'law-nav score' and line.split()[-2:] == ['2-2', '2-3']
    assert '2-1' not in done.stderr
