"""Whole beams of the hand-set reader (helpers.models.save_reader) on the demo world, worked out by hand.

The reader's logits are forward 3F, left 3L - 5 + 5b, right 3R - 5 + 5b, stop 1 (F, L, R: the
share of go/forward/walk, left, right words in the sentence; b = 1 when forward is blocked), and
they depend on nothing else: the decoder restarts at every sentence and keeps no memory, so a
step's log-probabilities depend only on the sentence and on whether the pose faces a wall. A
step's log-probability is its logit minus one of four log-normalisers (the softmax runs over all
four actions; beam search never extends ``forward`` into a wall but the wall still takes its share):

    w = WALL_TURN = ln(1 + 1 + e^1.5 + e)      "turn left" facing a wall: [0, 1.5, 0, 1]
    h = HALL_TURN = ln(1 + e^-3.5 + e^-5 + e)  "turn left" facing a hall: [0, -3.5, -5, 1]
    g = HALL_GO = ln(e^3 + e^-5 + e^-5 + e)    "go forward" facing a hall: [3, -5, -5, 1]
    G = WALL_GO = ln(e^3 + 1 + 1 + e)          "go forward" facing a wall: [3, 0, 0, 1]

"Turn right" has the same two (its left and right logits are swapped). w = 2.219, h = 1.323,
g = 3.128, G = 3.211; the inequalities used below: 2 < w < 2.5, 1.25 < h < 1.5, w - h > 0.5, G > g.
The demo world (x right, y down; heading 0 north, 90 east):

    (0,0) sofa --- (1,0) --- (2,0) lamp --- (3,0)
      |              |                        |
    (0,1)          (1,1) chair - (2,1)      (3,1) easel
      |              |                        |
    (0,2) hatrack - (1,2) --- (2,2) barstool - (3,2)

Beam search (width k): each step keeps the k best extensions of all live hypotheses together
(those ending in stop are finished); it ends once the k-th best finished score is at least the best
live one; the beam is the k best finished, one per end pose. A paragraph's next sentence starts
from the k best ends of the one before, scores carried over.
"""
import math

import pytest
from helpers.models import reader

from law_nav import beam_search, decoding
from law_nav.checkpoint import load_policy
from law_nav_sim.world import Pose, load_world

E = math.e
WALL_TURN = math.log(2 + math.exp(1.5) + E)                   # w
HALL_TURN = math.log(1 + math.exp(-3.5) + math.exp(-5) + E)   # h
HALL_GO = math.log(math.exp(3) + 2 * math.exp(-5) + E)        # g
WALL_GO = math.log(math.exp(3) + 2 + E)                       # G

CORNER = (3, 0)      # the north-east corner: walls north and east, halls south (grass) and west (blue)
DEAD_END = (2, 1)    # walls north, east and south; the gravel hall west to (1, 1)


def at(cell, *headings):
    """The poses of ``cell`` facing each of ``headings``."""
    return [Pose(*cell, heading) for heading in headings]


# "turn left" from (3, 0) facing the east wall: the final beam, (actions, poses, score), by width.
#   step 1, at (3,0,90) (a wall): left 1.5 - w, stop 1 - w, right -w (forward: the wall).
#     Width 2 keeps left (live, to (3,0,0)) and stop (finished: A = 1 - w); width 3 also right
#     (live, to (3,0,180), -w). One finished, fewer than k: go on.
#   step 2, width 2: the live left at (3,0,0) faces the north wall: left 3 - 2w, stop 2.5 - 2w,
#     right 1.5 - 2w. Kept: left (live, to (3,0,270)) and stop (C = 2.5 - 2w). Finished A, C; the
#     2nd best, C, is below the live 3 - 2w: go on. (A alone beats it, 1 - w > 3 - 2w as w > 2: a
#     search that ended once its best finished beat the live ones would end here, with A, C.)
#   step 2, width 3: the same three from (3,0,0), and from the right turn's (3,0,180), facing the
#     grass hall: stop 1 - w - h, forward -w - h, left -3.5 - w - h, right -5 - w - h. The three
#     best: 3 - 2w, 2.5 - 2w, 1 - w - h (above 1.5 - 2w as w - h > 0.5): left (live), C and
#     D = 1 - w - h (finished, at (3,0,180)). The 3rd best finished, D, is below 3 - 2w: go on.
#   step 3, at (3,0,270), the blue hall ahead: stop 4 - 2w - h, forward 3 - 2w - h, left
#     -0.5 - 2w - h, right -2 - 2w - h. Stop is B = 4 - 2w - h (above C as h < 1.5); forward (and
#     with width 3 left) live. Finished A, B, C (, D): the k-th best (B; C) is at least the live
#     3 - 2w - h: done.
TURN_LEFT_BEAMS = {
    2: [([], at(CORNER, 90), 1 - WALL_TURN),
        (['left', 'left'], at(CORNER, 90, 0, 270), 4 - 2 * WALL_TURN - HALL_TURN)],
    3: [([], at(CORNER, 90), 1 - WALL_TURN),
        (['left', 'left'], at(CORNER, 90, 0, 270), 4 - 2 * WALL_TURN - HALL_TURN),
        (['left'], at(CORNER, 90, 0), 2.5 - 2 * WALL_TURN)],
}


@pytest.fixture(scope='module')
def policy():
    return load_policy(reader())


def written_out(hypotheses):
    """The hypotheses as (actions, poses, score): what a failed comparison shows."""
    return [(h.actions, h.poses, h.score) for h in hypotheses]


def same_beam(found, expected):
    """Whether ``found`` hypotheses are ``expected`` (actions, poses, score) in order, scores to 1e-5."""
    return [(h.actions, h.poses) for h in found] == [(a, p) for a, p, _ in expected] and \
        [h.score for h in found] == pytest.approx([s for *_, s in expected], abs=1e-5)


@pytest.mark.parametrize('beam', TURN_LEFT_BEAMS)
def test_a_sentences_whole_final_beam_is_the_hand_worked_one(policy, beam):
    (found,) = beam_search.finals(policy, [(load_world('demo'), Pose(*CORNER, 90), [['turn', 'left']])], beam)
    assert same_beam(found, TURN_LEFT_BEAMS[beam]), written_out(found)
    assert all(h.starts == (0,) for h in found)


# "turn left. turn right" from (3, 0) facing the east wall, width 2. Sentence 1's beam is A
# (stop at once, 1 - w, facing the east wall) and B (left, left: 4 - 2w - h, facing the blue hall).
# "turn right" has the same normalisers w and h (logits [0, 0, 1.5, 1] at a wall, [0, -5, -3.5, 1] at
# a hall).
#   step 1: from A, facing the wall: right 2.5 - 2w (to (3,0,180)), stop 2 - 2w, left 1 - 2w; from
#     B, facing the hall: stop 5 - 2w - 2h, forward 4 - 2w - 2h, right 0.5 - 2w - 2h, left
#     -1 - 2w - 2h. The two best: A's right (live: 2.5 > 5 - 2h as h > 1.25) and B's stop
#     (finished: P = 5 - 2w - 2h, above A's stop as h < 1.5). One finished: go on.
#   step 2: A's right at (3,0,180) faces the grass hall: stop Q = 3.5 - 2w - h, forward
#     2.5 - 2w - h. Kept: Q (finished), forward (live). Finished P, Q (P - Q = 1.5 - h > 0): the
#     2nd best, Q, beats the live 2.5 - 2w - h: done.
# So the best paragraph, P, ends sentence 1 on B, not on sentence 1's best end A; from A alone
# the second sentence's best is Q (right, stop), worse by 1.5 - h.
PARAGRAPH = [['turn', 'left'], ['turn', 'right']]
PARAGRAPH_BEAM = [   # (actions, poses, score, where each sentence's actions start)
    (['left', 'left'], at(CORNER, 90, 0, 270), 5 - 2 * WALL_TURN - 2 * HALL_TURN, (0, 2)),
    (['right'], at(CORNER, 90, 180), 3.5 - 2 * WALL_TURN - HALL_TURN, (0, 0)),
]


def test_the_best_paragraph_goes_on_from_a_worse_first_sentence_end(policy):
    world, start = load_world('demo'), Pose(*CORNER, 90)
    (found,) = beam_search.finals(policy, [(world, start, PARAGRAPH)], beam=2)
    assert same_beam(found, [(a, p, s) for a, p, s, _ in PARAGRAPH_BEAM]), written_out(found)
    assert [h.starts for h in found] == [starts for *_, starts in PARAGRAPH_BEAM]
    best_first_end, *_ = beam_search.finals(policy, [(world, start, PARAGRAPH[:1])], beam=2)[0]
    assert (best_first_end.actions, best_first_end.score) == ([], pytest.approx(1 - WALL_TURN, abs=1e-5))
    # going on from sentence 1's best end only gives Q, worse than P by 1.5 - h
    best_from_there, *_ = beam_search.search_sentence(policy, world, [best_first_end], PARAGRAPH[1], beam=2)
    assert (best_from_there.actions, best_from_there.poses[-1]) == (['right'], Pose(*CORNER, 180))
    assert best_from_there.score == pytest.approx(3.5 - 2 * WALL_TURN - HALL_TURN, abs=1e-5)


# Reoriented: the start's cell, turned to face each of the four headings, the turns free (score 0).
FREE_TURNS = {0: [], 90: ['right'], 180: ['right', 'right'], 270: ['left']}   # by the clockwise angle


def turned(cell, start, faced):
    """The free turns from ``start`` to ``faced`` in ``cell`` and the poses they pass (start first)."""
    actions, headings = FREE_TURNS[(faced - start) % 360], [start]
    for action in actions:
        headings.append((headings[-1] + (90 if action == 'right' else -90)) % 360)
    return actions, at(cell, *headings)


# (cell, sentence): the final beam, width 2, as (heading faced, actions after the turns, poses after
# them, score); the same from every start heading but for the free turns.
#   "go forward" at the dead end: the seeds facing north, east and south (walls) offer stop 1 - G,
#     left and right -G; the one facing west (the gravel hall) forward 3 - g (to (1,1,270)), stop
#     1 - g, turns -5 - g.
#     Step 1 keeps its forward (live) and its stop (X = 1 - g, finished; above 1 - G). Step 2 at
#     (1,1,270), facing a wall: stop Y = 4 - g - G, left and right 3 - g - G: kept Y (finished) and
#     left (live); Y is the 2nd finished and beats the live left: done. Not reoriented, from
#     (2,1,90) the beam's best is stop at once facing the east wall, 1 - G: worse than X.
#   "turn right" in the corner: the seeds facing north and east (walls) offer right 1.5 - w, stop
#     1 - w, left -w; those facing south and west (halls) stop 1 - h, forward -h, turns lower
#     still. Step 1's two best are the two stops facing a hall, equal: both finished, nothing
#     live: done. The tie goes to the seed facing south, the seeds being in the order of the
#     headings they face.
REORIENTED = {
    (DEAD_END, 'go forward'): [(270, [], [], 1 - HALL_GO),
                               (270, ['forward'], at((1, 1), 270), 4 - HALL_GO - WALL_GO)],
    (CORNER, 'turn right'): [(180, [], [], 1 - HALL_TURN), (270, [], [], 1 - HALL_TURN)],
}


@pytest.mark.parametrize('start', [0, 90, 180, 270])
def test_the_four_seeds_face_the_four_headings_turned_for_free(start):
    seeds = beam_search.start_beam(load_world('demo'), Pose(*DEAD_END, start), reorient=True)
    expected = [turned(DEAD_END, start, faced) for faced in (0, 90, 180, 270)]
    assert [(h.actions, h.poses, h.score) for h in seeds] == [(a, p, 0.0) for a, p in expected]


@pytest.mark.parametrize('start', [0, 90, 180, 270])
@pytest.mark.parametrize('cell, text', REORIENTED)
def test_a_reoriented_final_beam_is_the_hand_worked_one_from_every_start_heading(policy, cell, text, start):
    world, pose = load_world('demo'), Pose(*cell, start)
    (found,) = beam_search.finals(policy, [(world, pose, [text.split()])], beam=2, reorient=[True])
    expected, starts, sentence_parts = [], [], []
    for faced, actions, poses, score in REORIENTED[cell, text]:
        turns, passed = turned(cell, start, faced)
        expected.append((turns + actions, passed + poses, score))
        starts.append((len(turns),))                          # sentence 1 begins after the turns
        sentence_parts.append([(actions, [Pose(*cell, faced)] + poses)])
    assert same_beam(found, expected), written_out(found)
    assert [h.starts for h in found] == starts
    assert [h.segments() for h in found] == sentence_parts    # what the sentence describes: no turns
    (chosen,) = decoding.routes(policy, [(world, pose, [text.split()])], beam=2, reorient=[True])
    assert chosen == found[0]


def test_without_reorientation_the_dead_end_stops_facing_its_wall(policy):
    """From (2,1,90), facing the east wall: stop at once, 1 - G (reoriented, X = 1 - g is better)."""
    (best, *_), = beam_search.finals(policy, [(load_world('demo'), Pose(*DEAD_END, 90), [['go', 'forward']])],
                                     beam=2)
    assert (best.actions, best.poses) == ([], at(DEAD_END, 90))
    assert best.score == pytest.approx(1 - WALL_GO, abs=1e-5)
