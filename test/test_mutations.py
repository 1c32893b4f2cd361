"""Planted bugs that fast tests must catch (issue 27): one row per mutation.

Each row replaces one text, found exactly once, in one file of a copy of the package (in a
temporary folder) and runs the row's tests there; every one of them must fail. The same tests must
pass on the unmutated copy, so a row fails when its text is gone from the library (rewritten: update
the row), when a named test no longer exists, or when the tests stop catching the bug.

To add a row: the bug as (file, text, replacement) and the fast tests (no DDS) that catch it.
A run per row: marked ``mutations``, left out of the default run (pytest.ini); ``.ci/run`` runs it.
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from typing import NamedTuple

import pytest
from conftest import REPO

pytestmark = pytest.mark.mutations


class Mutation(NamedTuple):
    file: str        # relative to the checkout
    text: str        # found exactly once in the file
    replacement: str
    tests: tuple     # node ids (test/x.py::test_name: every parametrization of it)


SCORE_EPISODE = 'test/test_score.py::test_an_episode_that_did_not_finish_is_never_scored'
SCORE_FIRST = 'test/test_score.py::test_the_first_finished_episode_of_an_example_is_the_one_scored'
PREEMPT_ALL = 'test/test_planner.py::test_preempt_all_ends_the_running_and_every_queued_instruction_preempted'
WATCH = ('test/test_planner.py::'
         'test_a_watch_sees_every_move_and_the_one_outcome_and_cancel_ends_its_instruction_preempted')
BEAM_WHOLE = 'test/test_beam_hand.py::test_a_sentences_whole_final_beam_is_the_hand_worked_one'
BEAM_PARAGRAPH = 'test/test_beam_hand.py::test_the_best_paragraph_goes_on_from_a_worse_first_sentence_end'
SHRINKING = ('test/test_model.py::test_members_whose_sentences_have_ended_stop_stepping_and_nothing_that_'
             'counts_changes')
MUTATIONS = {
    'score: an unfinished (timeout, preempted) episode scored': Mutation(
        'law_nav/score.py', "e['outcome']['status'] in FINISHED and ", '', (SCORE_EPISODE,)),
    'score: every status counts as finished': Mutation(
        'law_nav/wire.py', "FINISHED = ('stopped', 'max_steps')", 'FINISHED = STATUSES',
        (SCORE_EPISODE,)),
    'score: the last finished episode scored, not the first': Mutation(
        'law_nav/score.py', "done.setdefault(e['id'], e)", "done[e['id']] = e", (SCORE_FIRST,)),
    'wire: a boolean min_seq accepted as a number': Mutation(
        'law_nav/wire.py', 'if isinstance(min_seq, bool) or not isinstance(min_seq, int):',
        'if not isinstance(min_seq, int):',
        ('test/test_wire.py::test_a_min_seq_that_is_not_an_integer_is_refused',
         'test/test_planner.py::test_an_instruction_with_a_min_seq_that_is_no_integer_is_rejected')),
    'corpus: apostrophes and hyphens dropped from words': Mutation(
        'law_nav/corpus.py', '''TOKEN = re.compile(r"[\\w'-]+")''', '''TOKEN = re.compile(r"\\w+")''',
        ('test/test_words.py::test_english_words_keep_their_apostrophes_and_hyphens',
         'test/test_words.py::test_the_planner_reads_words_with_apostrophes_and_hyphens_whole')),
    'an action goal never ends: the watch is not told the outcome': Mutation(
        'law_nav/planner/worker.py', 'job.watch.ended(done)', 'None', (WATCH,)),
    'cancel leaves a queued instruction in the queue': Mutation(
        'law_nav/planner/worker.py', 'self._pending.remove(queued)', 'None', (WATCH,)),
    'deactivate: queued instructions dropped without an outcome': Mutation(
        'law_nav/planner/worker.py',
        "ended = [(job, outcome(job, 'preempted', reason)) for job in self._pending]",
        'ended = []', (PREEMPT_ALL,)),
    'deactivate: queued instructions preempted as rejected': Mutation(
        'law_nav/planner/worker.py',
        "ended = [(job, outcome(job, 'preempted', reason)) for job in self._pending]",
        "ended = [(job, outcome(job, 'rejected', reason)) for job in self._pending]", (PREEMPT_ALL,)),
    'training: a member stops stepping one step before its last path ends': Mutation(
        'law_nav/recurrent.py', 'sum(e > t for e in ends)', 'sum(e > t + 1 for e in ends)', (SHRINKING,)),
    'training: the rows sorted shortest first, so the running ones are no prefix': Mutation(
        'law_nav/recurrent.py', 'descending=True, stable=True', 'descending=False, stable=True',
        (SHRINKING,)),
    'beam: the search ends once the best finished hypothesis beats the live ones, not the k-th': Mutation(
        'law_nav/beam_search.py', 'self.finished[beam - 1].score >= keep[0][1].score',
        'self.finished[0].score >= keep[0][1].score', (BEAM_WHOLE, BEAM_PARAGRAPH)),
    "beam: a paragraph's next sentence starts from the best end of the one before only": Mutation(
        'law_nav/beam_search.py', 'for h in beams[i]] for i in todo]',
        'for h in beams[i][:1]] for i in todo]', (BEAM_PARAGRAPH,)),
}
COPIED = ('law_nav', 'law_nav_sim', 'test', 'pytest.ini')
LINKED = ('models', 'msg_docs')   # read only


def checkout(folder):
    """A copy of the package and its tests in ``folder`` (the shipped models linked); return it."""
    subprocess.run(['cp', '-r', *[str(REPO / name) for name in COPIED], str(folder)], check=True)
    for name in LINKED:
        (folder / name).symlink_to(REPO / name)
    return folder


def results(folder, tests):
    """{node id: outcomes} of running ``tests`` with pytest in the checkout ``folder``.

    The outcomes of a node id are those of its parametrizations: 'passed', 'failed', 'error' or
    'skipped'. The copy's own code is the one imported (PYTHONPATH; checked).
    """
    path = [str(folder)] + ([os.environ['PYTHONPATH']] if os.environ.get('PYTHONPATH') else [])
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(path)}   # the copy first
    where = subprocess.run([sys.executable, '-c', 'import law_nav, law_nav_sim; '
                            'print(law_nav.__file__); print(law_nav_sim.__file__)'],
                           capture_output=True, text=True, env=env, cwd=folder, check=True)
    assert all(line.startswith(str(folder)) for line in where.stdout.splitlines()), where.stdout
    report = folder / 'report.xml'
    done = subprocess.run([sys.executable, '-m', 'pytest', '-q', f'--junitxml={report}',
                           *tests], capture_output=True, text=True, env=env, cwd=folder, timeout=900)
    assert report.exists(), done.stdout[-3000:] + done.stderr[-3000:]
    found = {test: [] for test in tests}
    for case in ET.parse(report).iter('testcase'):
        module = case.get('classname').replace('.', '/') + '.py'
        name = case.get('name').split('[')[0]
        outcome = next((kind for kind in ('failure', 'error', 'skipped') if case.find(kind) is not None),
                       'passed')
        found.setdefault(f'{module}::{name}', []).append({'failure': 'failed'}.get(outcome, outcome))
    return found, done.stdout[-3000:]


def test_the_mutated_tests_pass_on_the_unmutated_package(tmp_path):
    tests = sorted({t for m in MUTATIONS.values() for t in m.tests})
    found, log = results(checkout(tmp_path), tests)
    assert {t: set(found[t]) for t in tests} == {t: {'passed'} for t in tests}, log


@pytest.mark.parametrize('name', MUTATIONS)
def test_a_planted_bug_fails_its_tests(tmp_path, name):
    m = MUTATIONS[name]
    source = checkout(tmp_path) / m.file
    text = source.read_text()
    assert text.count(m.text) == 1, f'{m.file} no longer holds {m.text!r} exactly once: update the row'
    source.write_text(text.replace(m.text, m.replacement))
    found, log = results(tmp_path, m.tests)
    assert {t: 'failed' in found[t] for t in m.tests} == {t: True for t in m.tests}, log
