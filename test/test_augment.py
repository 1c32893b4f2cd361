"""Speaker-driven data augmentation: speaker generation, route sampling, ``law-nav augment`` and
``law-nav train --synthetic``.

A tiny speaker and followers are trained by the real training code on a few examples of fold l.
"""
import json
import random

import pytest
import torch
from conftest import needs_corpus

from law_nav import augment, cli, corpus, folds, speaker
from law_nav.batch import Table
from law_nav.checkpoint import load_policy
from law_nav_sim.world import MIRROR

FOLD = ['--protocol', 'vdev', '--held-out', 'l', '--members', '2', '--quiet']
TRAINING_MAPS = {'grid', 'jelly', 'grid' + MIRROR, 'jelly' + MIRROR}


@pytest.fixture(scope='module')
def spoken(tmp_path_factory):
    """A speaker folder of fold l, trained on 200 examples."""
    out = tmp_path_factory.mktemp('augment') / 'speaker'
    assert cli.main(['train-speaker', *FOLD, '--hidden', '16', '--emb', '16', '--limit', '200',
                     '--epochs', '8', '--patience', '8', '--lr', '0.01', '--out', str(out)]) == 0
    return out


@pytest.fixture(scope='module')
def synthetic(spoken):
    """A synthetic file of fold l written by ``law-nav augment`` (60 examples)."""
    out = spoken.parent / 'synthetic.jsonl'
    assert cli.main(['augment', '--speaker', str(spoken), '--protocol', 'vdev', '--held-out', 'l',
                     '--count', '60', '--seed', '3', '--out', str(out)]) == 0
    return out


def routes_of(n=12, seed=0):
    """``n`` sampled routes of fold l as (map, start, actions) and as speaker routes (rows, actions)."""
    train_set, _ = folds.fold_data('vdev', 'l', 0)
    sampled = augment.sample_routes(train_set, n, random.Random(seed))
    table = Table()
    return sampled, [([table.index(m, p) for p in augment.path_of(m, s, a)], a) for m, s, a in sampled], table


@needs_corpus
def test_generated_sentences_are_vocabulary_words_scored_as_route_logp_scores_them(spoken):
    model, vocab, _ = speaker.load(spoken)
    _, routes, table = routes_of()
    for sample in (False, True):
        said = speaker.generate(model, vocab, table.features, routes, sample=sample,
                                generator=torch.Generator().manual_seed(1))
        assert len(said) == len(routes)
        words = [w for tokens, _ in said for w in tokens]
        assert words and set(words) <= set(vocab.words[3:])       # no <pad>, <unk> or END inside
        again = speaker.route_logp(model, vocab, table.features, routes, [t for t, _ in said])
        assert torch.allclose(torch.tensor([s for _, s in said]), torch.tensor(again), atol=1e-4)


@needs_corpus
def test_a_sentence_stops_at_the_end_word_or_at_max_words(spoken):
    model, vocab, _ = speaker.load(spoken)
    _, routes, table = routes_of(30)
    free = speaker.generate(model, vocab, table.features, routes, sample=True,
                            generator=torch.Generator().manual_seed(0))
    assert all(len(t) <= speaker.MAX_WORDS for t, _ in free)
    assert sum(len(t) < speaker.MAX_WORDS for t, _ in free) >= 0.8 * len(free)   # most drew END
    assert len({len(t) for t, _ in free}) > 1                           # at different lengths
    cut = speaker.generate(model, vocab, table.features, routes, max_words=2, sample=True,
                           generator=torch.Generator().manual_seed(0))
    assert [t for t, _ in cut] == [t[:2] for t, _ in free]              # the same draws, cut
    assert any(len(t) > 2 for t, _ in free)


@needs_corpus
def test_greedy_decoding_scores_above_samples(spoken):
    """Greedy takes the most probable word at each step: above the samples' median on every route,
    the best of five samples on most. (Not on all: a shorter sentence can score higher.)"""
    model, vocab, _ = speaker.load(spoken)
    _, routes, table = routes_of(12)
    greedy = speaker.generate(model, vocab, table.features, routes)
    g = torch.Generator().manual_seed(5)
    samples = [speaker.generate(model, vocab, table.features, routes, sample=True, generator=g)
               for _ in range(5)]
    best = 0
    for r, (tokens, score) in enumerate(greedy):
        drawn = sorted(s[r][1] for s in samples)
        assert score >= drawn[2] - 1e-4, (tokens, [s[r] for s in samples])
        best += score >= drawn[-1] - 1e-4
    assert best >= 0.75 * len(routes)
    assert any(s[r][0] != greedy[r][0] for s in samples for r in range(len(routes)))   # samples differ


@needs_corpus
def test_sampled_routes_copy_training_shapes_on_training_maps_and_never_walk_into_walls():
    train_set, _ = folds.fold_data('vdev', 'l', 0)
    shapes = {tuple(augment.shape(e.actions)) for e in train_set}
    sampled = augment.sample_routes(train_set, 400, random.Random(0))
    assert {m for m, _, _ in sampled} == TRAINING_MAPS
    for name, start, actions in sampled:
        assert actions[-1] == 'stop' and 'stop' not in actions[:-1]
        assert tuple(augment.shape(actions)) in shapes
        pose, world = start, corpus.world(name)
        world.check_pose(start)
        for a in actions:
            pose, ok = world.step(pose, a)
            assert ok, (name, start, actions)
    lengths = sorted(len(a) for _, _, a in sampled)
    corpus_lengths = sorted(len(e.actions) for e in train_set)
    assert abs(lengths[len(lengths) // 2] - corpus_lengths[len(corpus_lengths) // 2]) <= 1
    assert augment.sample_routes(train_set, 50, random.Random(1)) == \
        augment.sample_routes(train_set, 50, random.Random(1))
    assert {m for m, _, _ in augment.sample_routes(train_set, 100, random.Random(0), mirror=False)} \
        == {'grid', 'jelly'}


@needs_corpus
def test_augment_writes_legal_routes_on_the_folds_training_maps_only(synthetic):
    records = [json.loads(line) for line in synthetic.read_text().splitlines()]
    assert len(records) == 60 and {r['map'] for r in records} <= TRAINING_MAPS
    assert not any(r['map'].startswith('l') for r in records)
    examples = augment.read_synthetic(synthetic, sorted(TRAINING_MAPS))
    for r, e in zip(records, examples):
        assert e.tokens == r['tokens'] and e.actions == r['actions'] and r['tokens']
        assert corpus.replay(e) == ''


@needs_corpus
def test_a_speaker_of_another_fold_and_a_held_out_map_line_are_refused(spoken, synthetic, tmp_path, capsys):
    assert cli.main(['augment', '--speaker', str(spoken), '--held-out', 'grid', '--count', '3',
                     '--out', str(tmp_path / 'x.jsonl')]) == 1   # a data problem, not a usage one
    assert capsys.readouterr().err == \
        f'law-nav augment: {spoken}: the speaker of fold vdev/l, not of vdev/grid\n'
    line = json.loads(synthetic.read_text().splitlines()[0])
    bad = tmp_path / 'bad.jsonl'
    bad.write_text(json.dumps({**line, 'map': 'l'}) + '\n')
    with pytest.raises(ValueError, match="line 1: map 'l' is not a training map"):
        augment.read_synthetic(bad, augment.training_maps('vdev', 'l'))
    world, pose = corpus.world('grid'), corpus.world('grid').check_pose(line['start'])
    while world.step(pose, 'forward')[1]:
        pose = world.step(pose, 'forward')[0]
    bad.write_text(json.dumps({'map': 'grid', 'start': list(pose), 'tokens': ['go'],
                               'actions': ['forward', 'stop']}) + '\n')
    with pytest.raises(ValueError, match='walks into a wall'):
        augment.read_synthetic(bad, augment.training_maps('vdev', 'l'))


@needs_corpus
def test_train_with_synthetic_adds_them_to_training_only_and_records_the_file(synthetic, tmp_path):
    args = [*FOLD, '--hidden', '8', '--emb', '8', '--limit', '40', '--epochs', '1']
    assert cli.main(['train', *args, '--out', str(tmp_path / 'plain')]) == 0
    assert cli.main(['train', *args, '--synthetic', str(synthetic), '--out', str(tmp_path / 'synth')]) == 0
    plain = json.loads((tmp_path / 'plain' / folds.FOLD_FILE).read_text())
    synth = json.loads((tmp_path / 'synth' / folds.FOLD_FILE).read_text())
    assert synth['options']['synthetic'] == str(synthetic) and plain['options']['synthetic'] is None
    assert (synth['synthetic'], plain['synthetic']) == (60, 0)
    assert synth['train'] == plain['train'] + 60
    assert synth['validation'] == plain['validation']
    assert load_policy(tmp_path / 'synth').meta['synthetic'] == 60


@needs_corpus
def test_routes_on_generated_worlds_are_described_read_back_and_trained_on(spoken, tmp_path):
    train_set, _ = folds.fold_data('vdev', 'l', 0)
    shapes = {tuple(augment.shape(e.actions)) for e in train_set}
    sampled = augment.sample_routes(train_set, 200, random.Random(0), worlds=['gen-0', 'gen-1'])
    assert {m for m, _, _ in sampled} == {'gen-0', 'gen-1', 'gen-0' + MIRROR, 'gen-1' + MIRROR}
    for name, start, actions in sampled:
        assert tuple(augment.shape(actions)) in shapes
        augment.path_of(name, start, actions)            # never into a wall of its world
    out = tmp_path / 'generated.jsonl'
    assert cli.main(['augment', '--speaker', str(spoken), '--protocol', 'vdev', '--held-out', 'l',
                     '--count', '30', '--generated', '4', '--out', str(out)]) == 0
    records = [json.loads(line) for line in out.read_text().splitlines()]
    assert len(records) == 30 and {r['map'].removesuffix(MIRROR) for r in records} <= \
        {'gen-0', 'gen-1', 'gen-2', 'gen-3'}
    examples = augment.read_synthetic(out, augment.training_maps('vdev', 'l'))
    assert all(corpus.replay(e) == '' and e.tokens for e in examples)
    args = [*FOLD, '--hidden', '8', '--emb', '8', '--limit', '20', '--epochs', '1']
    assert cli.main(['train', *args, '--synthetic', str(out), '--out', str(tmp_path / 'follower')]) == 0
    assert json.loads((tmp_path / 'follower' / folds.FOLD_FILE).read_text())['synthetic'] == 30
