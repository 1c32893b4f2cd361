"""The planner's logic without ROS: the real sim bookkeeping (Episodes) in this process."""

import queue

import pytest
from conftest import REPO, needs_corpus
from helpers.graph import AT_WALL, WALK
from helpers.loop import InProcess
from helpers.models import HELD_OUT, held_out_model, held_out_sample, walker

from law_nav import beam_search, corpus, greedy
from law_nav.checkpoint import load_policy
from law_nav.model_files import training_maps
from law_nav.planner.jobs import parse_instruction
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav.policy import MAX_STEPS
from law_nav_sim.episode import Episodes
from law_nav_sim.world import DEMO_WORLD, Pose


def as_poses(outcome):
    return [Pose(**p) for p in outcome['poses']]


@needs_corpus
@pytest.mark.parametrize('decode, singles, paragraphs', [('greedy', 40, 5), ('beam', 15, 4)])
def test_closed_loop_equals_offline_decoding_in_process(decode, singles, paragraphs):
    policy = load_policy(held_out_model())
    loop = InProcess(policy, decode=decode, beam_width=4, reorient='off')
    world = corpus.world(HELD_OUT)
    for e in held_out_sample(corpus.load_single(), singles) + \
            held_out_sample(corpus.load_paragraphs(), paragraphs):
        loop.reset(HELD_OUT, e.start)
        out = loop.run(e.text)
        sentences = [corpus.tokenize(s) for s in corpus.split_sentences(e.text)]
        offline = greedy.follow(policy, world, e.start, sentences) if decode == 'greedy' else \
            beam_search.follow(policy, world, e.start, sentences, 4)
        assert (out['actions'], as_poses(out)) == offline, e.id
        assert out['status'] in ('stopped', 'max_steps') and out['sentences'] == len(sentences)
        assert out['replans'] == 0
    loop.planner.close()


@needs_corpus
def test_the_best_hypothesis_cut_into_sentences_is_beam_search_follow():
    policy = load_policy(held_out_model())
    world = corpus.world(HELD_OUT)
    for e in held_out_sample(corpus.load_paragraphs(), 6):
        sentences = [corpus.tokenize(s) for s in corpus.split_sentences(e.text)]
        for reorient in (False, True):
            [[best, *_]] = beam_search.finals(policy, [(world, e.start, sentences)], 4, MAX_STEPS,
                                              reorient=[reorient])
            actions, poses = best.actions, best.poses
            if not reorient:
                assert (actions, poses) == beam_search.follow(policy, world, e.start, sentences, 4)
            executed = best.segments(turns=True)
            assert len(executed) == len(best.segments()) == len(sentences)
            assert [a for seg, _ in executed for a in seg] == actions
            assert [executed[0][1][0]] + [p for _, ps in executed for p in ps[1:]] == poses
            turns = actions[:best.starts[0]]
            assert set(turns) <= {'left', 'right'} and len(turns) <= 2 and (reorient or not turns)
            assert best.segments()[0] == (executed[0][0][len(turns):], executed[0][1][len(turns):])


def test_walker_walks_to_the_wall_in_both_decoders():
    for decode in ('greedy', 'beam'):
        loop = InProcess(load_policy(walker()), decode=decode, reorient='off')
        loop.reset('demo', [0, 0, 90])
        out = loop.run('go forward')
        assert (out['status'], out['actions']) == ('stopped', ['forward'] * 3), decode
        assert out['final_pose'] == {'x': 3, 'y': 0, 'heading': 90}
        assert loop.sim.episode == 2   # the final stop ended the sim's episode
        loop.planner.close()


def test_beam_replans_from_the_actual_pose_when_the_sim_differs(tmp_path):
    """The sim's world lacks a hall the planner's copy has: every planned forward there fails."""
    walled = tmp_path / 'walled.xml'
    walled.write_text(DEMO_WORLD.read_text().replace(
        '<edge node1="1,0" node2="2,0" wall="fish" floor="blue"></edge>', ''))
    loop = InProcess(load_policy(walker()), decode='beam', world='demo', max_steps=6, reorient='off')
    loop.reset(str(walled), [0, 0, 90])
    out = loop.run('go forward')
    assert out['actions'] == ['forward'] * 6 and out['replans'] == 5
    assert out['status'] == 'max_steps' and out['final_pose'] == {'x': 1, 'y': 0, 'heading': 90}
    greedy_loop = InProcess(load_policy(walker()), decode='greedy', max_steps=6)
    greedy_loop.reset(str(walled), [0, 0, 90])
    out = greedy_loop.run('go forward')   # greedy sees the wall in the live view
    assert (out['status'], out['actions']) == ('stopped', ['forward'])
    for lp in (loop, greedy_loop):
        lp.planner.close()


def test_beam_on_a_world_without_the_pose_is_rejected(tmp_path):
    bigger = tmp_path / 'bigger.xml'
    node, edge = '<node x="4" y="0" item=""/>', '<edge node1="3,0" node2="4,0" wall="fish" floor="blue"/>'
    bigger.write_text(DEMO_WORLD.read_text().replace('</nodes>', node + '</nodes>')
                      .replace('</edges>', edge + '</edges>'))
    loop = InProcess(load_policy(walker()), decode='beam', world='demo', reorient='off')
    loop.reset(str(bigger), [4, 0, 270])
    out = loop.run('go forward')
    assert out['status'] == 'rejected' and out['actions'] == []
    assert out['reason'] == 'cannot plan: pose (4, 0, 270) is not a node and heading of world Demo'
    loop.planner.close()


@pytest.mark.parametrize('data, expected', [
    ('go left', (None, 'go left', ['go left'], 0, '')),
    ('turn left. go forward\nstop!', (None, None, ['turn left', 'go forward', 'stop'], 0, '')),
    ('{"id": "a", "text": "go. left", "min_seq": 3}', ('a', 'go. left', ['go', 'left'], 3, '')),
    ('{"id": 5, "sentences": ["go. on", "left"]}', ('5', 'go. on\nleft', ['go. on', 'left'], 0, '')),
    ('{"text": "go"}', (None, 'go', ['go'], 0, '')),
    ('42', (None, '42', ['42'], 0, '')),
    ('\x1b[1;31mgo\x1b[0m left\x1b]0;title\x07', (None, None, ['go  left'], 0, '')),
    ('{"sentences": ["\\u001b[0mgo", "left\\u001b[K"]}', (None, None, [' go', 'left '], 0, '')),
    ('[1, 2]', (None, None, None, 0, 'a JSON instruction must be an object, not a list')),
    (' {"id": "bad-json", "text": "go forward"', (None, None, None, 0, "not valid JSON (Expecting ','")),
    ('[go forward', (None, None, None, 0, 'not valid JSON (Expecting value')),
    ('{"text": 5}', (None, None, None, 0, 'needs "text"')),
    ('{"text": "go", "sentences": ["go"]}', (None, None, None, 0, 'needs "text"')),
    ('{"id": [1], "text": "go"}', (None, None, None, 0, '"id" must be')),
    ('{"id": true, "text": "go"}', (None, None, None, 0, '"id" must be')),
    ('{"id": "auto-3", "text": "go"}', (None, None, None, 0, "must not start with 'auto-'")),
    ('{"text": "go", "min_seq": "3"}', (None, None, None, 0, '"min_seq" must be')),
])
def test_parse_instruction(data, expected):
    job, problem = parse_instruction(data)
    ident, text, sentences, min_seq, why = expected
    assert job.id == ident and job.min_seq == min_seq and why in problem and bool(why) == bool(problem)
    if text is not None:
        assert job.text == text
    if sentences is not None and not problem:
        assert job.sentences == sentences


def test_bad_settings_are_refused():
    policy = load_policy(walker())
    for bad in ({'decode': 'sample'}, {'busy_policy': 'drop'}, {'beam_width': 0},
                {'max_steps': 0}, {'queue_size': -1}, {'observation_timeout': 0.0},
                {'max_chars': 0}, {'world': 'nowhere'}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            Planner(policy, Settings(**bad), print, print)


class Crowded(InProcess):
    """Another client's junk and two turns reach the sim before each of the planner's actions."""

    def act(self, action):
        for other in ('jump', 'left', 'right'):
            self.planner.observe(self.sim.act(other)[0])
        super().act(action)


def test_other_clients_actions_are_skipped_while_waiting_for_the_answer():
    loop = Crowded(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run('go forward')
    assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)
    assert loop.sim.seq == 1 + 4 * (len(WALK) + 1)   # each answer came after three others
    loop.planner.close()


class Restarting(InProcess):
    """The sim dies with the planner's first action and a new one starts, as it was at first."""

    restarted = False

    def act(self, action):
        if self.restarted:
            return super().act(action)
        self.restarted, self.sim = True, Episodes()
        self.reset('demo', [0, 0, 90])   # the same seq 1 reset observation once more


def test_a_sim_restarted_before_it_answered_the_first_action_ends_the_run():
    loop = Restarting(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run('go forward')
    assert out['status'] == 'preempted' and 'restarted' in out['reason'] and out['actions'] == []
    out = loop.run('go forward')
    assert (out['status'], out['actions'], out['final_pose']) == ('stopped', WALK, AT_WALL)
    loop.planner.close()


def test_no_sim_times_out_then_works_once_it_answers():
    loop = InProcess(load_policy(walker()), decode='greedy', observation_timeout=0.2)
    out = loop.run('go forward')
    assert out['status'] == 'timeout' and 'is the sim running' in out['reason']
    assert out['final_pose'] is None and out['actions'] == []
    loop.reset('demo', [0, 0, 90])
    assert loop.run('go forward')['status'] == 'stopped'
    loop.planner.close()


def test_automatic_ids_have_their_own_namespace():
    loop = InProcess(load_policy(walker()), decode='greedy')
    loop.reset('demo', [0, 0, 90])
    ids = [loop.run(data)['id'] for data in
           ('go', '{"id": "1", "text": "go"}', '{"text": "go"}', '{"id": 2, "text": "go"}', '',
            '{"id": "auto-9", "text": "go"}', '{"id": "x", "text": "go"')]
    assert ids == ['auto-1', '1', 'auto-2', '2', 'auto-3', 'auto-4', 'auto-5']
    loop.planner.close()


def test_the_default_model_says_it_was_trained_on_every_map():
    assert training_maps(load_policy(REPO / 'models' / 'default').meta).startswith(
        'trained on all three maps (grid, jelly, l; protocol default): no map is held out')
    assert training_maps(load_policy(REPO / 'models' / 'vdev' / 'l').meta) == \
        'trained on grid and jelly; map l held out (protocol vdev)'
    assert training_maps({}) == 'training maps not recorded'


class Unanswered(InProcess):
    """A sim that takes the planner's actions and never answers them."""

    def __init__(self, policy, **settings):
        self.sent = queue.Queue()
        super().__init__(policy, **settings)

    def act(self, action):
        self.sent.put(action)


def test_preempt_all_ends_the_running_and_every_queued_instruction_preempted():
    """What deactivate does (msg_docs/planner.md, Lifecycle): A runs, B and C wait in the queue."""
    loop = Unanswered(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    loop.planner.instruct('{"id": "A", "text": "go forward"}')
    assert loop.sent.get(timeout=60) == 'forward'   # A's first action, unanswered: A is running
    for ident in ('B', 'C'):
        loop.planner.instruct(f'{{"id": "{ident}", "text": "go forward"}}')
    assert loop.planner.status() == {'running': 'A', 'waiting': 2}
    assert loop.planner.preempt_all('the planner was deactivated')   # once every outcome is sent
    ended = {}
    while not loop.outcomes.empty():
        out = loop.outcomes.get_nowait()
        ended[out['id']] = (out['status'], out['reason'], out['actions'], out['poses'])
    assert ended == {'A': ('preempted', 'the planner was deactivated', [], [{'x': 0, 'y': 0, 'heading': 90}]),
                     'B': ('preempted', 'the planner was deactivated', [], []),
                     'C': ('preempted', 'the planner was deactivated', [], [])}
    assert loop.planner.status() == {'running': None, 'waiting': 0}
    loop.planner.close()


def test_a_min_seq_never_reached_ends_the_instruction_timeout():
    loop = InProcess(load_policy(walker()), observation_timeout=0.5)
    loop.reset('demo', [0, 0, 90])   # observation seq 1
    out = loop.run('{"id": "late", "text": "go forward", "min_seq": 5}')
    assert (out['status'], out['actions'], out['final_pose'], out['final_seq']) == ('timeout', [], None, None)
    assert out['reason'] == 'no observation with seq >= 5 (min_seq) within 0.5 s; the latest is seq 1'
    loop.planner.close()


@pytest.mark.parametrize('min_seq', ['true', '2.5', '"3"', 'null'])
def test_an_instruction_with_a_min_seq_that_is_no_integer_is_rejected(min_seq):
    loop = InProcess(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run(f'{{"id": "m", "text": "go forward", "min_seq": {min_seq}}}')
    assert (out['id'], out['status'], out['actions'], out['final_pose'], out['final_seq']) == \
        ('m', 'rejected', [], None, None)
    assert out['reason'] == 'a JSON instruction\'s "min_seq" must be an integer'
    assert loop.sim.seq == 1   # nothing was sent to the sim
    loop.planner.close()


def test_an_instructions_reorient_overrides_the_planners():
    """The walker (forward until blocked) from the demo start under beam decoding: reoriented, the
    free turn to face the north wall and stop at once is its best route; not, it walks east."""
    for setting, default in (('first', ['left']), ('off', WALK)):
        loop = InProcess(load_policy(walker()), decode='beam', reorient=setting)
        cases = (('', default), (', "reorient": true', ['left']), (', "reorient": false', WALK))
        for asked, actions in cases:
            loop.reset('demo', [0, 0, 90])
            out = loop.run(f'{{"text": "go forward"{asked}}}')
            assert (out['status'], out['actions']) == ('stopped', actions), (setting, asked)
        loop.planner.close()


def test_greedy_rejects_an_instruction_that_asks_to_reorient():
    loop = InProcess(load_policy(walker()), decode='greedy')
    loop.reset('demo', [0, 0, 90])
    out = loop.run('{"id": "r", "text": "go forward", "reorient": true}')
    assert (out['id'], out['status'], out['actions']) == ('r', 'rejected', [])
    assert out['reason'] == '"reorient": true needs decode beam (greedy decides each step as the robot faces)'
    out = loop.run('{"id": "f", "text": "go forward", "reorient": false}')
    assert (out['status'], out['actions']) == ('stopped', WALK)
    loop.planner.close()


class Watch:
    """What the follow_instruction action's goal sees of its instruction (jobs.Job.watch)."""

    def __init__(self):
        self.steps, self.outcomes = [], []

    def step(self, action, pose, sentence):
        self.steps.append((action, pose, sentence))

    def ended(self, outcome):
        self.outcomes.append(outcome)


def test_a_watch_sees_every_move_and_the_one_outcome_and_cancel_ends_its_instruction_preempted():
    loop = InProcess(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    watch = Watch()
    loop.planner.instruct('{"id": "W", "text": "go forward. go forward"}', watch)
    out = loop.outcomes.get(timeout=60)
    assert watch.outcomes == [out] and out['actions'] == WALK
    assert watch.steps == [('forward', p, 0) for p in out['poses'][1:]]   # the second sentence: no move

    loop = Unanswered(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    first, queued, other = Watch(), Watch(), Watch()
    loop.planner.instruct('{"id": "A", "text": "go forward"}', first)
    assert loop.sent.get(timeout=60) == 'forward'   # A's first action, unanswered: A is running
    loop.planner.instruct('{"id": "B", "text": "go forward"}', queued)
    loop.planner.cancel(queued, 'canceled')        # a queued one ends at once
    assert [(o['id'], o['status'], o['reason']) for o in queued.outcomes] == [('B', 'preempted', 'canceled')]
    loop.planner.cancel(other, 'canceled')         # a watch of no instruction: nothing happens
    assert loop.planner.status() == {'running': 'A', 'waiting': 0}
    loop.planner.cancel(first, 'canceled')         # the running one at its next step
    assert loop.outcomes.get(timeout=60)['id'] == 'B'
    out = loop.outcomes.get(timeout=60)
    assert (out['id'], out['status'], out['reason']) == ('A', 'preempted', 'canceled')
    assert first.outcomes == [out] and other.outcomes == [] and loop.outcomes.empty()
    loop.planner.close()
