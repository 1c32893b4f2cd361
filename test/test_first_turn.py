"""The chosen start heading against the gold one (law_nav.first_turn), on hand-made examples.

The reader (helpers.models.save_reader) on the demo world, reoriented, beam 2, as worked out in
test_beam_hand: "go forward" at the dead end (2, 1) sets off facing west (270) and stops at once;
"turn right" in the corner (3, 0) sets off facing south (180) and stops at once.
"""
from helpers.models import reader

from law_nav import first_turn
from law_nav.checkpoint import load_policy
from law_nav.corpus import make_example
from law_nav_sim.world import Pose


def test_the_gold_start_heading_is_the_one_faced_at_the_first_forward_step():
    turn_then_walk = [Pose(2, 1, 180), Pose(2, 1, 270), Pose(1, 1, 270), Pose(1, 1, 0)]
    assert first_turn.first_heading(turn_then_walk) == 270
    assert first_turn.first_heading([Pose(3, 0, 90), Pose(3, 0, 180)]) == 180   # never moves: the last


def test_landmark_words_are_the_maps_names_and_their_forms_in_the_vocabulary():
    vocabulary = ['the', 'butterflies', 'pink-flowered', 'grassy', 'hat', 'rack', 'stool', 'bar', 'but',
                  'ba', 'lamps', 'walls', 'pink', 'towards', 'wood-floored']
    assert first_turn.landmark_words(vocabulary) == {'butterflies', 'pink-flowered', 'grassy', 'hat', 'rack',
                                                     'stool', 'bar', 'lamps', 'wood-floored'}
    assert first_turn.landmark_words(['hat', 'stool', 'bar']) == {'stool', 'bar'}   # no 'rack': 'hat' is not


def sentence(id, text, raw_path):
    return make_example(id, 'demo', text, raw_path, 'right'), [text.split()]


def test_rows_and_table_of_the_reader():
    instructions = [
        sentence('1-1', 'go forward', [(2, 1, -1), (2, 1, 270), (1, 1, 270)]),   # right seed, stops short
        sentence('2-1', 'turn right', [(3, 0, -1), (3, 0, 180)]),                 # right seed, solved
        sentence('3-1', 'turn right', [(3, 0, -1), (3, 0, 270)]),                 # wrong seed (180)
        sentence('3-2', 'turn right', [(3, 0, 270), (3, 0, 0)]),                  # known start: left out
    ]
    rows = first_turn.rows(load_policy(reader()), instructions, 'single', {'forward'}, beam=2)
    assert [(r['id'], r['landmark'], r['chosen'], r['gold'], r['moved'], r['success']) for r in rows] == [
        ('1-1', True, 270, 270, 270, False), ('2-1', False, 180, 180, 180, True),
        ('3-1', False, 180, 270, 180, False)]
    turned_first = {'landmark': True, 'chosen': 0, 'gold': 90, 'moved': 90, 'success': True}   # by hand
    table = first_turn.table(rows + [turned_first])
    assert table['all']['seed']['right'] == {'n': 4, 'rate': 0.5, 'stderr': 0.25}
    landmark, no_landmark = table['landmark'], table['no_landmark']
    assert landmark['seed']['accuracy_right'] == {'n': 1, 'rate': 0.0, 'stderr': 0.0}
    assert landmark['seed']['accuracy_wrong'] == {'n': 1, 'rate': 1.0, 'stderr': 0.0}
    assert landmark['first_move']['right']['rate'] == 1.0
    assert landmark['first_move']['accuracy_right']['rate'] == 0.5
    assert landmark['first_move']['accuracy_wrong']['n'] == 0
    seed = no_landmark['seed']
    assert [seed[k]['rate'] for k in ('right', 'accuracy_right', 'accuracy_wrong')] == [0.5, 1.0, 0.0]
    assert no_landmark['first_move'] == seed
