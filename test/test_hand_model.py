"""A model with hand-set weights (helpers.models.save_reader) whose decisions are worked out by hand.

The reader's logits are forward 3F, left 3L - 5 + 5b, right 3R - 5 + 5b, stop 1 (F, L, R: the
share of go/forward/walk, left, right words in the sentence; b = 1 when forward is blocked). On the
demo world, by hand:

- "go forward" from (0, 0, 90): halls ahead at (0, 0), (1, 0), (2, 0): logits [3, -5, -5, 1], so
  forward three times; at (3, 0) forward is blocked: [3, 0, 0, 1] with forward masked, so stop.
  Beam (width 2) keeps "stop at once" (log p = 1 - ln Z_open) as its best: going on costs
  ln p_forward each step and ends with a blocked stop worth less than the first one.
- "turn left" from (3, 0, 90), facing the east wall: [0, 1.5, 0, 1]: left; (3, 0, 0) faces the
  north wall: left again; (3, 0, 270) has the blue hall ahead: [0, -3.5, -5, 1]: stop. Beam again
  prefers stopping at once (ln(e / Z_wall) beats ln p_left + ln p_stop).
- "turn right" from (3, 0, 90): right to (3, 0, 180), the grass hall ahead: stop. Beam agrees.
- "walk to the lamp": F = 1/4, forward 0.75 < stop 1: stop at once.
"""
import math
from queue import Queue

import pytest
import torch
from helpers.models import reader

from law_nav import beam_search, greedy
from law_nav.checkpoint import load_policy
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav_sim.episode import Episodes
from law_nav_sim.observation import observe
from law_nav_sim.world import Pose, load_world

E = math.e
Z_OPEN = math.exp(3) + E + 2 * math.exp(-5)      # "go forward", a hall ahead: [3, -5, -5, 1]
Z_END = math.exp(3) + E + 2                      # "go forward", a wall ahead: [3, 0, 0, 1]
Z_WALL = 1 + math.exp(1.5) + 1 + E               # "turn left/right", a wall ahead: [0, 1.5, 0, 1]
Z_TURNED = 1 + math.exp(-3.5) + math.exp(-5) + E  # "turn ...", a hall ahead: [0, -3.5, -5, 1]

LOGITS = [   # (sentence, pose, logits forward left right stop), all by hand
    (['go', 'forward'], (0, 0, 90), [3, -5, -5, 1]),
    (['go', 'forward'], (3, 0, 90), [3, 0, 0, 1]),
    (['turn', 'left'], (3, 0, 90), [0, 1.5, 0, 1]),
    (['turn', 'left'], (3, 0, 270), [0, -3.5, -5, 1]),
    (['turn', 'right'], (3, 0, 180), [0, -5, -3.5, 1]),
    (['walk', 'to', 'the', 'lamp'], (0, 0, 90), [0.75, -5, -5, 1]),
    (['florp', 'zibble'], (1, 1, 180), [0, -5, -5, 1]),
    (['go', 'go', 'left', 'left'], (2, 1, 90), [1.5, 1.5, 0, 1]),   # a dead end: b = 1
]

GREEDY = {   # (sentence, start): (actions, final pose)
    ('go forward', (0, 0, 90)): (['forward'] * 3, (3, 0, 90)),
    ('turn left', (3, 0, 90)): (['left', 'left'], (3, 0, 270)),
    ('turn right', (3, 0, 90)): (['right'], (3, 0, 180)),
    ('walk to the lamp', (0, 0, 90)): ([], (0, 0, 90)),
    ('go forward', (3, 2, 270)): (['forward'] * 3, (0, 2, 270)),
    ('go forward', (2, 1, 90)): ([], (2, 1, 90)),
}

BEAM2 = {   # width 2: (actions, score) of the best hypothesis
    ('go forward', (0, 0, 90)): ([], 1 - math.log(Z_OPEN)),
    ('turn left', (3, 0, 90)): ([], 1 - math.log(Z_WALL)),
    ('turn right', (3, 0, 90)): (['right'], 1.5 - math.log(Z_WALL) + 1 - math.log(Z_TURNED)),
}


@pytest.fixture(scope='module')
def policy():
    return load_policy(reader())


@pytest.mark.parametrize('tokens, pose, logits', LOGITS)
def test_step_probabilities_are_the_hand_set_logits(policy, tokens, pose, logits):
    sentence = policy.encode(tokens)
    probs, _ = policy.step(sentence, policy.start(sentence), [observe(load_world('demo'), Pose(*pose))])
    assert torch.allclose(probs[0], torch.softmax(torch.tensor(logits, dtype=torch.float), -1), atol=1e-6)


@pytest.mark.parametrize('text, start', GREEDY)
def test_greedy_decisions(policy, text, start):
    actions, poses = greedy.follow(policy, load_world('demo'), Pose(*start), [text.split()])
    assert (actions, poses[-1]) == (GREEDY[text, start][0], Pose(*GREEDY[text, start][1]))
    assert beam_search.follow(policy, load_world('demo'), Pose(*start), [text.split()], beam=1) == \
        (actions, poses)   # width 1 is greedy


def test_greedy_multi_sentence_and_the_step_cap(policy):
    world, start = load_world('demo'), Pose(0, 0, 90)
    sentences = [['go', 'forward'], ['turn', 'right'], ['go', 'forward']]
    actions, poses = greedy.follow(policy, world, start, sentences)
    assert actions == ['forward'] * 3 + ['right'] + ['forward'] * 2 and poses[-1] == Pose(3, 2, 180)
    # max_steps 2: the first sentence is cut at (2, 0); "turn right" there (a hall ahead) stops at
    # once; the last "go forward" takes the one hall left
    actions, poses = greedy.follow(policy, world, start, sentences, max_steps=2)
    assert actions == ['forward'] * 3 and poses[-1] == Pose(3, 0, 90)
    assert greedy.follow_sentence(policy, world, start, ['go', 'forward'], max_steps=2) == \
        (['forward'] * 2, [start, Pose(1, 0, 90), Pose(2, 0, 90)], False)


@pytest.mark.parametrize('text, start', BEAM2)
def test_beam_decisions(policy, text, start):
    world, pose = load_world('demo'), Pose(*start)
    [best, *_] = beam_search.search_sentence(policy, world, [beam_search.Hypothesis(0.0, [], [pose])],
                                             text.split(), beam=2)
    actions, score = BEAM2[text, start]
    assert best.actions == actions and best.score == pytest.approx(score, abs=1e-5)
    assert beam_search.follow(policy, world, pose, [text.split()], beam=2)[0] == actions


def test_beam_keeps_the_two_best_end_poses(policy):
    """"go forward" from (0, 0, 90), width 2: stop at once, then one forward and stop."""
    world, start = load_world('demo'), Pose(0, 0, 90)
    found = beam_search.search_sentence(policy, world, [beam_search.Hypothesis(0.0, [], [start])],
                                        ['go', 'forward'], beam=2)
    p_forward = math.exp(3) / Z_OPEN
    assert [(h.actions, h.poses[-1]) for h in found] == [([], start), (['forward'], Pose(1, 0, 90))]
    assert [h.score for h in found] == pytest.approx(
        [1 - math.log(Z_OPEN), math.log(p_forward) + 1 - math.log(Z_OPEN)], abs=1e-5)


class Loop:
    """A Planner wired to an in-process sim (Episodes): each action is answered at once."""

    def __init__(self, policy, **settings):
        self.sim, self.outcomes = Episodes(), Queue()
        self.planner = Planner(policy, Settings(**settings), self.act, self.outcomes.put)
        self.sent = []

    def act(self, action):
        self.sent.append(action)
        self.planner.observe(self.sim.act(action)[0])

    def run(self, start, data):
        self.planner.observe(self.sim.reset('demo', list(start)))
        self.sent = []
        self.planner.instruct(data)
        return self.outcomes.get(timeout=60)


@pytest.mark.parametrize('decode', ['greedy', 'beam'])
def test_the_planner_takes_the_hand_worked_decisions(policy, decode):
    loop = Loop(policy, decode=decode, beam_width=2 if decode == 'beam' else 10, reorient='off')
    expected = GREEDY if decode == 'greedy' else BEAM2
    for (text, start), (actions, *_) in expected.items():
        out = loop.run(start, text)
        assert (out['status'], out['actions'], loop.sent) == ('stopped', actions, actions + ['stop'])
    loop.planner.close()


def test_the_planner_max_steps_in_a_non_final_sentence(policy):
    loop = Loop(policy, max_steps=2, decode='greedy')
    out = loop.run((0, 0, 90), 'go forward. turn right. go forward')
    assert (out['status'], out['actions'], out['final_pose']) == \
        ('max_steps', ['forward'] * 3, {'x': 3, 'y': 0, 'heading': 90})
    assert out['reason'] == 'sentence 1 of 3 reached max_steps (2) without stopping'
    assert loop.sent == ['forward'] * 3 + ['stop']          # the last sentence stopped: stop is sent
    out = loop.run((0, 0, 90), 'turn right. go forward')
    assert (out['status'], out['actions']) == ('max_steps', ['forward'] * 2)
    assert out['reason'] == 'sentence 2 of 2 reached max_steps (2) without stopping'
    assert loop.sent == ['forward'] * 2                     # the last one did not: no stop
    loop.planner.close()
