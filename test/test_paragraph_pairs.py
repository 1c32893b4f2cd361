"""Paragraph-pair training (``folds.paragraph_pairs``, ``law-nav train --paragraph-pairs``) and
scoring a fold's validation split (``law-nav evaluate --split validation``)."""
import json

import pytest
from conftest import needs_corpus
from helpers.routes import end_of

from law_nav import checkpoint, cli, corpus, folds


@needs_corpus
@pytest.mark.parametrize('held_out', corpus.MAPS)
def test_pairs_come_only_from_training_paragraphs_and_chain(held_out):
    train, valid = folds.fold_data('vdev', held_out, 0)
    pairs, skipped = folds.paragraph_pairs(train)
    train_ids, by = {e.id for e in train}, {e.id: e for e in train}
    held = {folds.paragraph_of(e) for e in valid}
    assert pairs and all(set(p.sentence_ids) <= train_ids for p in pairs)
    assert all(p.map != held_out and folds.paragraph_of(p) not in held for p in pairs)
    # every consecutive pair of every all-training paragraph is either built or counted as skipped
    expected = chained = 0
    for p in corpus.load_paragraphs():
        if p.sentence_ids and set(p.sentence_ids) <= train_ids:
            for a, b in zip(p.sentence_ids, p.sentence_ids[1:]):
                expected += 1
                chained += by[a].path[-1] == by[b].path[0]
    assert (len(pairs), len(pairs) + skipped) == (chained, expected)
    assert skipped > 0          # the corpus has consecutive sentences that do not chain
    for p in pairs:
        a, b = (by[i] for i in p.sentence_ids)
        assert p.id == f'{a.id}+{b.id}' and p.map == a.map == b.map
        assert p.tokens == a.tokens + b.tokens == corpus.tokenize(p.text)
        assert a.path[-1] == b.path[0] and p.path == a.path + b.path[1:]
        assert p.start == a.start and p.goal == b.goal
        assert p.actions == a.actions[:-1] + b.actions and p.actions.count('stop') == 1
        assert corpus.replay(p) == ''                    # the joined gold actions reach b's goal
    mirrored = folds.with_mirror_images(pairs)[len(pairs):]
    assert len(mirrored) == len(pairs) and all(corpus.replay(m) == '' for m in mirrored)
    assert all(m.map == p.map + corpus.MIRROR and m.actions == [corpus.SWAP.get(x, x) for x in p.actions]
               for p, m in zip(pairs, mirrored))


@needs_corpus
def test_a_sentence_outside_the_training_part_removes_its_paragraph():
    train, _ = folds.fold_data('vdev', 'l', 0)
    pairs, _ = folds.paragraph_pairs(train)
    victim = pairs[0].sentence_ids[1]
    fewer, _ = folds.paragraph_pairs([e for e in train if e.id != victim])
    lost = folds.paragraph_of(pairs[0])
    assert not any(folds.paragraph_of(p) == lost for p in fewer)
    assert [p.id for p in fewer] == [p.id for p in pairs if folds.paragraph_of(p) != lost]


@needs_corpus
def test_training_with_and_without_paragraph_pairs(tmp_path, capsys):
    meta, logs = {}, {}
    for flag in ('--no-op', '--paragraph-pairs'):
        out = tmp_path / flag.strip('-')
        argv = ['train', '--protocol', 'vdev', '--held-out', 'l', '--out', str(out), '--members', '2',
                '--epochs', '2', '--limit', '40', '--hidden', '8', '--emb', '8', '--quiet']
        assert cli.main(argv + ([flag] if flag != '--no-op' else [])) == 0
        capsys.readouterr()
        meta[flag] = json.loads((out / folds.FOLD_FILE).read_text())
        logs[flag] = [json.loads(line) for line in open(out / 'train.jsonl')]
        assert checkpoint.load_policy(out).model is not None
    off, on = meta['--no-op'], meta['--paragraph-pairs']
    train, _ = folds.fold_data('vdev', 'l', 0)
    pairs, skipped = folds.paragraph_pairs(train[:40])
    assert pairs
    assert off['train'] == 2 * 40 and 'paragraph_pairs' not in off       # off: today's set, mirrored
    assert off['options']['paragraph_pairs'] is False and on['options']['paragraph_pairs'] is True
    assert (on['paragraph_pairs'], on['paragraph_pairs_skipped']) == (len(pairs), skipped)
    assert on['train'] == 2 * (40 + len(pairs)) and on['validation'] == off['validation']
    assert [r['epoch'] for r in logs['--paragraph-pairs']] == [1, 2]
    assert all(r['loss'] > 0 for r in logs['--paragraph-pairs'])


@needs_corpus
def test_evaluate_scores_the_validation_split_of_each_fold(tmp_path, capsys):
    for name in ('jelly', 'l'):
        assert cli.main(['train', '--protocol', 'vdev', '--held-out', name, '--out', str(tmp_path / name),
                         '--members', '1', '--epochs', '1', '--limit', '20', '--hidden', '8',
                         '--emb', '8', '--quiet']) == 0
    capsys.readouterr()
    predictions = tmp_path / 'pred.jsonl'
    for task in ('single', 'multi'):
        assert cli.main(['evaluate', '--models', str(tmp_path), '--map', 'jelly', '--map', 'l',
                         '--task', task, '--split', 'validation', '--limit', '6',
                         '--predictions', str(predictions), '--json']) == 0
        out = json.loads(capsys.readouterr().out)
        assert out['split'] == 'validation' and out['n'] == 12
        assert {m: r['n'] for m, r in out['per_map'].items()} == {'jelly': 6, 'l': 6}   # by fold
        rows = [json.loads(line) for line in open(predictions)]
        hits = 0
        for fold in ('jelly', 'l'):
            train, valid = folds.fold_data('vdev', fold, 0)
            valid_ids, train_ids = {e.id for e in valid}, {e.id for e in train}
            expected = folds.validation(checkpoint.load_policy(tmp_path / fold).meta, task)[:6]
            mine = [r for r in rows if r['fold'] == fold]
            assert [r['id'] for r in mine] == [e.id for e, _ in expected]
            for r, (e, words) in zip(mine, expected):
                assert r['map'] == e.map != fold                       # a training map of the fold
                ids = [e.id] if task == 'single' else e.sentence_ids
                assert set(ids) <= valid_ids and not set(ids) & train_ids
                assert len(words) == len(ids)
                pose = end_of(corpus.world(e.map), e.start, r['actions'])
                assert list(pose) == r['final_pose']
                n = 3 if task == 'single' else 2
                hits += list(pose)[:n] == list(e.goal)[:n]
        assert out['accuracy'] == hits / 12
    for task in ('single', 'multi'):           # from another start heading: the examples start there
        assert cli.main(['evaluate', '--models', str(tmp_path), '--map', 'l', '--task', task, '--split',
                         'validation', '--start-heading', 'h+180', '--limit', '20',
                         '--predictions', str(predictions), '--json']) == 0
        assert json.loads(capsys.readouterr().out)['heading'] == 'h+180'
        valid = folds.validation(checkpoint.load_policy(tmp_path / 'l').meta, task)[:20]
        turned = [corpus.with_start_heading(e, 'h+180') for e, _ in valid]
        assert sum(t.start != e.start for t, (e, _) in zip(turned, valid)) >= 2
        for r, t in zip([json.loads(line) for line in open(predictions)], turned, strict=True):
            assert list(end_of(corpus.world(t.map), t.start, r['actions'])) == r['final_pose']
    with pytest.raises(SystemExit):
        cli.main(['evaluate', '--models', str(tmp_path), '--task', 'multi', '--split', 'validation',
                  '--start', 'sentence'])
    assert '--split validation scores --start paragraph' in capsys.readouterr().err
