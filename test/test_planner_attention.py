"""The planner's ``attention`` parameter: each decision's weights over the words, in the outcome."""
import torch
from conftest import REPO
from helpers.loop import InProcess

from law_nav import alignment
from law_nav.checkpoint import load_policy
from law_nav.corpus import split_sentences
from law_nav_sim.world import Pose, load_world

TEXT = 'turn right and go forward to the hatrack. turn left and walk forward to the stool'
START = Pose(0, 0, 90)


def run(policy, **settings):
    loop = InProcess(policy, **settings)
    loop.reset('demo', START)
    out = loop.run(TEXT)
    loop.planner.close()
    return out


def test_outcome_has_the_weights_of_every_decision_only_when_asked():
    policy = load_policy(REPO / 'models' / 'default')
    assert 'attention' not in run(policy)
    for decode in ('greedy', 'beam'):
        out = run(policy, decode=decode, attention=True, reorient='off')
        offline = alignment.route(policy, load_world('demo'), START, split_sentences(TEXT), decode)
        assert out['status'] == 'stopped' and len(out['attention']) == len(offline) == 2
        assert [a for s in out['attention'] for a in s['actions'] if a != 'stop'] == out['actions']
        for got, want in zip(out['attention'], offline):
            assert got['words'] == want.words and got['actions'] == want.decisions
            weights = torch.tensor(got['weights'])
            assert weights.shape == (len(want.decisions), len(want.words)) and torch.all(weights >= 0)
            assert torch.allclose(weights.sum(-1), torch.ones(len(weights)), atol=1e-3)
            assert torch.allclose(weights, want.attention, atol=1e-4)


def test_a_sentence_cut_by_max_steps_has_no_stop_row():
    policy = load_policy(REPO / 'models' / 'default')
    out = run(policy, attention=True, max_steps=1)
    assert out['status'] == 'max_steps'
    for sentence in out['attention']:
        assert len(sentence['actions']) == len(sentence['weights']) <= 1
        assert 'stop' not in sentence['actions'] or len(sentence['actions']) == 1
