import json

import pytest
from conftest import CORPUS, needs_corpus

from law_nav.features import NUM_FEATURES, featurize
from law_nav_sim.observation import observe
from law_nav_sim.world import HEADINGS, Pose, load_world


@needs_corpus
def test_features_match_neuralwalker_for_every_node_and_heading():
    """featurize(observe(...)) == objvec + capfeat[h, h-90, h+90, h+180] for all 400 poses."""
    maps = json.loads((CORPUS / 'neuralwalker' / 'mapscap1000.json').read_text())
    checked = mismatched = 0
    for m in maps:
        world = load_world(m['name'][len('map-'):-len('.xml')])
        assert {(n['x'], n['y']) for n in m['nodes']} == set(world.items)
        for node in m['nodes']:
            for h in HEADINGS:
                expected = list(node['objvec'])
                for turn in (0, -90, 90, 180):
                    expected += node['capfeat'][str((h + turn) % 360)]
                got = featurize(observe(world, Pose(node['x'], node['y'], h)))
                checked += 1
                mismatched += got != pytest.approx(expected)
    assert (checked, mismatched) == (400, 0)


def test_demo_observation():
    view = observe(load_world('demo'), Pose(0, 0, 90))
    assert view['item'] == 'sofa'
    assert view['forward'] == {'blocked': False, 'halls': [
        {'floor': 'blue', 'wall': 'fish', 'item': ''},
        {'floor': 'blue', 'wall': 'fish', 'item': 'lamp'},
        {'floor': 'blue', 'wall': 'fish', 'item': ''}]}
    assert [h['item'] for h in view['right']['halls']] == ['', 'hatrack']
    assert view['left'] == view['behind'] == {'blocked': True, 'halls': []}
    assert json.loads(json.dumps(view)) == view
    assert len(featurize(view)) == NUM_FEATURES == 78
