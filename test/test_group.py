"""Several folds and seeds as one batched model: each member trains as it would alone."""
import json

import pytest
import torch
from conftest import needs_corpus

from law_nav import cli, folds
from law_nav.checkpoint import load_member
from law_nav.train import Fold, train_folds

CONFIG = {'emb': 8, 'hidden': 8, 'dropout': 0.5}
TINY = ['--protocol', 'vdev', '--limit', '40', '--hidden', '8', '--emb', '8', '--members', '2',
        '--epochs', '2', '--quiet']


def train(out, *more):
    assert cli.main(['train', *TINY, '--out', str(out), *more]) == 0


def fold(name, seed, limit, members):
    train_set, valid_set = folds.fold_sets('vdev', name, seed, limit=limit, mirror=True)
    return Fold(train_set, valid_set[:20], seed, members, name=name)


@needs_corpus
def test_a_member_trained_in_a_group_gets_the_weights_it_gets_alone():
    # three folds of two maps and two seeds, of different sizes (so they finish at different steps)
    # and vocabularies, and different member counts
    group = [fold('l', 3, 30, 2), fold('grid', 4, 20, 1), fold('l', 4, 24, 2)]
    together = train_folds(group, CONFIG, epochs=2, progress=False)
    assert len({len(vocab) for _, vocab, _ in together}) > 1                 # a table as wide as the largest
    for f, (model, vocab, meta) in zip(group, together):
        alone, vocab2, meta2 = train_folds([f], CONFIG, epochs=2, progress=False)[0]
        assert vocab.words == vocab2.words and model.config == alone.config
        assert [m['epoch'] for m in meta] == [m['epoch'] for m in meta2]
        assert [m['valid_accuracy'] for m in meta] == pytest.approx([m['valid_accuracy'] for m in meta2])
        for k, v in alone.state_dict().items():
            assert torch.allclose(model.state_dict()[k], v, atol=1e-6), (f.name, f.seed, k)
    # the members did train, each its own way: seeds 3 and 4 on map l differ
    first, second = together[0][0].state_dict(), together[2][0].state_dict()
    assert not torch.allclose(first['dec.T.weight'], second['dec.T.weight'], atol=1e-3)


@needs_corpus
def test_held_out_all_writes_each_fold_as_a_lone_training_does(tmp_path, capsys):
    train(tmp_path / 'all', '--held-out', 'all', '--seeds', '3,4')
    assert len(capsys.readouterr().out.splitlines()) == 6            # one line per fold and seed
    train(tmp_path / 'jelly', '--held-out', 'jelly', '--seed', '4')
    grouped, alone = tmp_path / 'all' / 'seed-4' / 'jelly', tmp_path / 'jelly'
    for name in ('grid', 'jelly', 'l'):
        assert sorted(p.name for p in (tmp_path / 'all' / 'seed-3' / name).iterdir()) == \
            ['fold.json', 'member-00.pt', 'member-01.pt', 'train.jsonl']
    record, record2 = (json.loads((f / 'fold.json').read_text()) for f in (grouped, alone))
    assert {k: v for k, v in record.items() if k not in ('train_seconds', 'members')} == \
        {k: v for k, v in record2.items() if k not in ('train_seconds', 'members')}
    assert record['options']['held_out'] == 'jelly' and record['options']['seed'] == 4
    for m in range(2):
        config, words, state, meta = load_member(grouped / f'member-{m:02d}.pt')
        config2, words2, state2, meta2 = load_member(alone / f'member-{m:02d}.pt')
        assert (config, words, meta['epoch']) == (config2, words2, meta2['epoch'])
        for k, v in state.items():        # equal up to float rounding (one int8 step of each column)
            step = v.abs().amax(-2, keepdim=True) / 127 if v.dim() > 1 else v.abs().max() / 127
            assert ((v - state2[k]).abs() <= step + 1e-3).all(), (m, k)
    logs = [[json.loads(line) for line in open(f / 'train.jsonl')] for f in (grouped, alone)]
    assert [r['valid_accuracy_members'] for r in logs[0]] == [r['valid_accuracy_members'] for r in logs[1]]


@needs_corpus
def test_feature_dropout_draws_each_members_own_masks_in_a_group_as_alone():
    group = [fold('l', 3, 24, 2), fold('grid', 4, 20, 1)]
    together = train_folds(group, CONFIG, epochs=1, progress=False, feature_dropout=0.3)
    for f, (model, _, _) in zip(group, together):
        alone = train_folds([f], CONFIG, epochs=1, progress=False, feature_dropout=0.3)[0][0]
        for k, v in alone.state_dict().items():
            assert torch.allclose(model.state_dict()[k], v, atol=1e-6), (f.name, k)
    plain = train_folds(group[:1], CONFIG, epochs=1, progress=False)[0][0]
    assert not torch.allclose(plain.state_dict()['E.weight'], together[0][0].state_dict()['E.weight'],
                              atol=1e-4)   # the masks reach the model
