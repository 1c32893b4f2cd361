"""``law-nav train --init-from``: going on from trained members (a warm start of the same fold)."""
import json

import pytest
from conftest import needs_corpus

from law_nav import cli
from law_nav.checkpoint import load_member

TINY = ['--protocol', 'vdev', '--held-out', 'l', '--limit', '60', '--hidden', '8', '--emb', '8',
        '--members', '2', '--quiet']


def train(out, *more):
    assert cli.main(['train', *TINY, '--out', str(out), *more]) == 0
    return json.loads((out / 'fold.json').read_text())['members']


@needs_corpus
def test_going_on_starts_from_the_given_members_and_keeps_epoch_0_if_nothing_beats_it(tmp_path):
    first = train(tmp_path / 'a', '--epochs', '2')
    kept = train(tmp_path / 'b', '--epochs', '0', '--init-from', str(tmp_path / 'a'))
    for m in range(2):
        _, words, state, _ = load_member(tmp_path / 'a' / f'member-{m:02d}.pt')
        _, words2, state2, meta2 = load_member(tmp_path / 'b' / f'member-{m:02d}.pt')
        assert words == words2 and meta2['epoch'] == 0
        for k, v in state.items():        # the start itself, saved again (one int8 step at most)
            step = v.abs().amax(-2, keepdim=True) / 127 if v.dim() > 1 else v.abs().max() / 127
            assert ((v - state2[k]).abs() <= step + 1e-3).all(), (m, k)
        # the start's accuracy is the first run's best, up to what int8 rounding moves (a sentence)
        assert abs(kept[m]['start_valid_accuracy'] - first[m]['valid_accuracy']) <= 1 / 30 + 1e-6
    going_on = train(tmp_path / 'c', '--epochs', '1', '--init-from', str(tmp_path / 'a'))
    assert all(g['valid_accuracy'] >= g['start_valid_accuracy'] for g in going_on)
    assert all(g['epoch'] in (0, 1) for g in going_on)


@needs_corpus
def test_members_of_another_config_are_refused(tmp_path):
    train(tmp_path / 'a', '--epochs', '1')
    with pytest.raises(ValueError, match='another config or vocabulary'):
        train(tmp_path / 'b', '--epochs', '1', '--hidden', '6', '--init-from', str(tmp_path / 'a'))
    assert not list((tmp_path / 'b').glob('member-*.pt'))
    assert len(list((tmp_path / 'a').glob('member-*.pt'))) == 2      # the start is left alone
