"""Metrics on hand-made cases, the paragraph split, and a tiny run through train and evaluate."""
import json

import pytest
from conftest import needs_corpus

from law_nav import checkpoint, cli, corpus, folds, metrics
from law_nav.report import render
from law_nav_sim.world import Pose


def run(task, goal, final):
    return metrics.result(task, '1-1', 'grid', goal, final, corpus.load_single()[0], ['go'])


@needs_corpus
def test_scores_on_hand_made_cases():
    goal = Pose(1, 6, 90)
    results = [run('single', goal, Pose(1, 6, 90)),     # exact
               run('single', goal, Pose(1, 6, 0)),      # right cell, wrong heading
               run('multi', goal, Pose(1, 6, 0)),       # multi ignores the heading
               run('multi', goal, Pose(1, 7, 0))]       # one hall away
    s = metrics.summarize(results)
    assert s['n'] == 4 and s['accuracy'] == 0.5
    assert s['per_map'] == {'grid': {'n': 4, 'accuracy': 0.5}}
    assert s['within'] == {'0': 0.75, '1': 1.0, '2': 1.0, '3': 1.0}
    assert s['stderr'] == 0.25                                    # sqrt(0.5 * 0.5 / 4)
    first = corpus.load_single()[0]
    assert s['unknown_start']['n'] == (4 if corpus.unknown_start(first) else 0)
    assert s['unknown_start_no_landmark']['n'] == s['unknown_start']['n']   # 'go' names nothing
    assert metrics.names_landmark(['face', 'the', 'easel']) and not metrics.names_landmark(['go', 'two'])


@needs_corpus
def test_split_by_paragraph_does_not_leak():
    tr, va = folds.fold_data('vdev', 'grid', seed=0)
    assert {e.map for e in tr + va} == {'jelly', 'l'}
    assert not {folds.paragraph_of(e) for e in tr} & {folds.paragraph_of(e) for e in va}
    assert 0.07 < len(va) / (len(tr) + len(va)) < 0.13
    assert folds.fold_data('vdev', 'grid', seed=0) == (tr, va)
    clean = folds.without_copies_of(va, tr)
    def key(e):
        return e.map, tuple(e.tokens), tuple(e.path)
    assert 0 < len(clean) < len(va) and not {key(e) for e in clean} & {key(e) for e in tr}
    tr2, va2 = folds.fold_data('vtest', 'grid', seed=0)
    assert {e.map for e in va2} == {'grid'} and len(tr2) == len(tr) + len(va)


@needs_corpus
def test_the_region_split_validates_on_cells_no_training_route_visits():
    tr, va = folds.fold_data('vdev', 'l', seed=0, validation_split='region')
    everything = folds.training_maps_examples('vdev', 'l')
    regions = folds.held_regions(everything, 0)
    assert set(regions) == {'grid', 'jelly'} == {e.map for e in tr} == {e.map for e in va}
    for name, region in regions.items():
        cells = set().union(*(folds.cells_of(e) for e in everything if e.map == name))
        assert region <= cells and len(region) == round(folds.REGION_FRACTION * len(cells))
        seen = set().union(*(folds.cells_of(e) for e in tr if e.map == name))
        assert not seen & region and all(folds.cells_of(e) <= region for e in va if e.map == name)
    crossing = [e for e in everything if e not in tr and e not in va]
    assert crossing and all(folds.cells_of(e) & regions[e.map] and not folds.cells_of(e) <= regions[e.map]
                            for e in crossing)
    assert folds.fold_data('vdev', 'l', 0, validation_split='region') == (tr, va)
    assert folds.held_regions(everything, 1) != regions
    meta = {'protocol': 'vdev', 'held_out': 'l', 'options': {'seed': 0, 'validation_split': 'region'}}
    ids = {e.id for e in va}
    paragraphs = folds.validation(meta, 'multi')
    assert paragraphs and all(set(p.sentence_ids) <= ids and folds.cells_of(p) <= regions[p.map]
                              for p, _ in paragraphs)
    assert [e.id for e, _ in folds.validation(meta)] == [e.id for e in folds.without_copies_of(va, tr)]
    old = folds.validation({**meta, 'options': {'seed': 0}})     # no split recorded: by paragraph
    assert [e.id for e, _ in old] == [e.id for e in folds.fold_sets('vdev', 'l', 0)[1]]


@needs_corpus
def test_multi_examples_are_all_paragraphs():
    first = {e.id: e.start for e in corpus.load_single()}
    by_path, by_sentence = ([p for name in ('grid', 'jelly', 'l') for p, _ in folds.examples_of(
        'multi', name, start)] for start in folds.STARTS)
    assert len(by_sentence) == len(by_path) == 706
    assert sum(not p.sentence_ids for p in by_path) == 4
    assert all(p.start == (first[p.sentence_ids[0]] if p.sentence_ids else p.path[0]) for p in by_sentence)
    assert all(p.start == p.path[0] for p in by_path)
    assert [p.goal for p in by_sentence] == [p.goal for p in by_path]
    moved = [(a, b) for a, b in zip(by_sentence, by_path) if a.start != b.start]
    assert len(moved) == 122 and sum(a.start[:2] != b.start[:2] for a, b in moved) == 12
    p, sentences = folds.examples_of('multi', 'grid')[0]
    assert len(sentences) == len(p.sentence_ids)
    empty = [(p, s) for name in ('grid', 'jelly', 'l') for p, s in folds.examples_of('multi', name)
             if not p.sentence_ids]
    assert all(s == [corpus.tokenize(t) for t in corpus.split_sentences(p.text)] for p, s in empty)
    planner = folds.examples_of('multi', 'grid', segmentation='planner')
    assert all(s == [corpus.tokenize(t) for t in corpus.split_sentences(p.text)] for p, s in planner)
    gold, one = (folds.examples_of('multi', 'grid', segmentation=s) for s in ('gold', 'joined'))
    assert [p for p, _ in one] == [p for p, _ in gold]
    assert all(j == [[w for sentence in s for w in sentence]] for (_, s), (_, j) in zip(gold, one))
    assert sum(len(s) > 1 for _, s in gold) > 100


@needs_corpus
def test_start_headings_turn_the_start_and_keep_the_goal():
    convention = folds.examples_of('single', 'l')
    unknown = [e for e, _ in convention if corpus.unknown_start(e)]
    assert len(unknown) == sum(1 for e in corpus.load_single() if e.map == 'l' and e.raw_path[0][2] == -1)
    for heading, offset, first in (('h', 0, []), ('h+90', 90, ['left']), ('h+180', 180, ['left', 'left'])):
        turned = {e.id: e for e, _ in folds.examples_of('single', 'l', heading=heading)}
        for e in unknown:
            t = turned[e.id]
            assert t.start.heading == (e.start.heading + 90 + offset) % 360   # e starts at h - 90
            assert t.goal == e.goal and corpus.replay(t) == ''
            assert t.actions == first + e.actions[1:]                          # e's first action: right
    known = [e for e, _ in convention if not corpus.unknown_start(e)]
    same = {e.id: e for e, _ in folds.examples_of('single', 'l', heading='h+180')}
    assert all(same[e.id] == e for e in known)
    paragraphs = folds.examples_of('multi', 'l', heading='h')
    assert all(p.start.heading == (q.start.heading + 90) % 360     # a one-pose path has no turn
               for (p, _), (q, _) in zip(paragraphs, folds.examples_of('multi', 'l')) if len(q.path) > 1)


@needs_corpus
def test_tiny_training_run_then_evaluate_and_report(tmp_path, capsys):
    for name in ('grid', 'jelly', 'l'):
        assert cli.main(['train', '--protocol', 'vdev', '--held-out', name, '--out',
                         str(tmp_path / 'vdev' / name),
                           '--members', '2', '--epochs', '2', '--limit', '40', '--hidden', '16',
                           '--emb', '16', '--quiet']) == 0
        assert cli.main(['train', '--lang', 'zh', '--protocol', 'vdev', '--held-out', name, '--out',
                           str(tmp_path / 'vdev-zh' / name), '--members', '1', '--epochs', '1', '--limit',
                           '20', '--hidden', '8', '--emb', '8', '--quiet']) == 0
    (tmp_path / 'vtest').symlink_to(tmp_path / 'vdev')
    log = [json.loads(line) for line in open(tmp_path / 'vdev' / 'grid' / 'train.jsonl')]
    assert [r['epoch'] for r in log] == [1, 2] and len(log[0]['valid_accuracy_members']) == 2
    names = sorted(p.name for p in (tmp_path / 'vdev' / 'grid').glob('member-*.pt'))
    assert names == ['member-00.pt', 'member-01.pt']
    capsys.readouterr()
    predictions = tmp_path / 'pred.jsonl'
    for task, decode in (('single', 'greedy'), ('multi', 'beam')):
        assert cli.main(['evaluate', '--models', str(tmp_path / 'vdev'), '--task', task, '--decode', decode,
                              '--beam', '3', '--limit', '2', '--predictions', str(predictions),
                              '--json']) == 0
        out = json.loads(capsys.readouterr().out)
        assert out['n'] == 6 and set(out['per_map']) == {'grid', 'jelly', 'l'}
        assert set(out['within']) == {'0', '1', '2', '3'} and 0 <= out['accuracy'] <= 1
        rows = [json.loads(line) for line in open(predictions)]
        assert len(rows) == 6 and set(rows[0]) == {'id', 'map', 'task', 'actions', 'final_pose'}
        assert out['start'] == ('paragraph' if task == 'multi' else None)
        assert out['stderr'] == (out['accuracy'] * (1 - out['accuracy']) / 6) ** 0.5
        # the accuracy, recounted from the predictions against the corpus goals (start, then replay)
        gold = {e.id: e for name in ('grid', 'jelly', 'l') for e, _ in folds.examples_of(task, name)}
        hits = 0
        for r in rows:
            e = gold[r['id']]
            pose = e.start
            for action in r['actions']:
                pose, _ = corpus.world(r['map']).step(pose, action)
            assert list(pose) == list(r['final_pose']) and r['map'] == e.map
            n = 3 if task == 'single' else 2
            hits += list(r['final_pose'])[:n] == list(e.goal)[:n]
        assert out['accuracy'] == hits / 6
    assert cli.main(['evaluate', '--models', str(tmp_path / 'vdev'), '--task', 'multi', '--start', 'sentence',
                          '--limit', '2', '--json']) == 0
    assert json.loads(capsys.readouterr().out)['start'] == 'sentence'
    assert cli.main(['evaluate', '--models', str(tmp_path / 'vdev'), '--start-heading', 'all',
                          '--limit', '30', '--map', 'l', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out['headings']) == list(corpus.START_HEADINGS)
    assert out['mean_over_headings']['accuracy'] == sum(r['accuracy'] for r in out['headings'].values()) / 4
    assert out['headings']['h']['unknown_start']['n'] > 0
    # reoriented, one run stands for all four headings: it is what each heading's own run gives
    common = ['evaluate', '--models', str(tmp_path / 'vdev'), '--decode', 'beam', '--beam', '3',
              '--reorient', 'unknown', '--limit', '12', '--map', 'l', '--json']
    for task in ('single', 'multi'):
        alone = {}
        for heading in corpus.START_HEADINGS:
            assert cli.main([*common, '--task', task, '--start-heading', heading]) == 0
            alone[heading] = json.loads(capsys.readouterr().out)
        assert cli.main([*common, '--task', task, '--start-heading', 'all']) == 0
        out = json.loads(capsys.readouterr().out)
        for heading, r in alone.items():
            assert {k: out['headings'][heading][k] for k in ('accuracy', 'per_map', 'unknown_start')} == \
                {k: r[k] for k in ('accuracy', 'per_map', 'unknown_start')}, (task, heading)
    assert cli.main(['evaluate', '--models', str(tmp_path / 'nothing'), '--json']) == 1
    md, raw = tmp_path / 'RESULTS.md', tmp_path / 'results.json'
    readme = tmp_path / 'README.md'
    readme.write_text(f'# x\n{render.README_START}\nold\n{render.README_END}\ntail\n')
    argv = ['--models', str(tmp_path), '--limit', '2', '--out', str(md), '--json-out', str(raw),
            '--readme', str(readme)]
    assert cli.main(['report', *argv]) == 0
    assert 'old' not in readme.read_text() and '| Mei et al. 2016 (vdev, paper) | 69.98 | 26.07 |' in \
        readme.read_text() and readme.read_text().endswith('tail\n')
    text = md.read_text()
    assert '69.98' in text and '| **this repository (vdev)** |' in text and 'Table 3' in text
    runs = json.loads(raw.read_text())['runs']
    assert len(runs) == 25 and sum(r['start'] == 'paragraph' for r in runs) == 10
    assert sorted((r['task'], r['decode'], r['start']) for r in runs if r['lang'] == 'zh') == [
        ('multi', 'beam', 'paragraph'), ('multi', 'beam', 'sentence'), ('multi', 'greedy', 'paragraph'),
        ('single', 'beam', None), ('single', 'greedy', None)]
    assert '| **this repository (vdev, Mandarin)** |' in readme.read_text()
    assert '## 1a. Mandarin instructions beside English' in text and 'Chen (2012)' in text
    assert '`law-nav evaluate --models ' + str(tmp_path) + '/vdev-zh --task single --decode beam --beam 10 ' \
        '--lang zh --limit 2 --json`' in text and '| models/vdev-zh/grid | 1 |' in text
    assert '### Where a paragraph starts' in text
    assert '--task multi --decode beam --beam 10 --start paragraph' in text
    assert '--task multi --decode beam --beam 10 --start sentence' in text
    robust = json.loads(raw.read_text())['robustness']
    assert [(r['task'], r['decode'], r['heading']) for r in robust] == [
        ('single', 'greedy', 'all'), ('single', 'beam', 'all'), ('multi', 'beam', 'all'),
        ('multi', 'beam', 'convention')]
    assert robust[-1]['segmentation'] == 'planner' and robust[1]['headings']['h+180']['n'] == 6
    assert '### 1b. From any start heading' in text and '| **mean of the four** |' in text
    assert '--start-heading all' in text and '--segmentation planner' in text


@needs_corpus
def test_mirror_option_adds_the_mirror_images_to_training_only(tmp_path, capsys):
    for flag, train_size in (('--mirror', 40), ('--no-mirror', 20)):
        out = tmp_path / flag
        assert cli.main(['train', '--protocol', 'vdev', '--held-out', 'grid', '--out', str(out),
                         '--members', '1',
                           '--epochs', '1', '--limit', '20', '--hidden', '8', '--emb', '8', flag,
                           '--quiet']) == 0
        *_, meta = checkpoint.load_member(out / 'member-00.pt')
        assert (meta['train'], meta['validation']) == (train_size, 20)
        assert meta['options']['mirror'] == (flag == '--mirror')
        assert json.loads(capsys.readouterr().out.splitlines()[-1])['train'] == train_size


@needs_corpus
def test_mandarin_training_stores_its_language_and_evaluation_reads_mandarin(tmp_path, capsys):
    out = tmp_path / 'zh'
    assert cli.main(['train', '--lang', 'zh', '--protocol', 'vdev', '--held-out', 'l', '--out', str(out),
                       '--members', '1', '--epochs', '1', '--limit', '30', '--hidden', '8', '--emb', '8',
                       '--quiet']) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])['lang'] == 'zh'
    _, words, _, meta = checkpoint.load_member(out / 'member-00.pt')
    assert meta['lang'] == meta['options']['lang'] == 'zh'
    assert '左' in words and all(len(w) == 1 or w.isascii() for w in words)
    assert checkpoint.load_policy(out).lang == 'zh'
    zh, en = ({e.id: e for e in corpus.load_single(lang=lang)} for lang in ('zh', 'en'))
    assert [e.tokens for e, _ in folds.examples_of('single', 'l', lang='zh')] == \
        [zh[e.id].tokens for e in en.values() if e.map == 'l']
    for argv in ([], ['--lang', 'zh']):
        assert cli.main(['evaluate', '--models', str(out), '--map', 'l', '--limit', '3', '--json',
                         *argv]) == 0
        assert json.loads(capsys.readouterr().out)['lang'] == 'zh'
    assert cli.main(['evaluate', '--models', str(out), '--map', 'l', '--limit', '3', '--lang', 'en']) == 1
    assert 'trained on Mandarin instructions (lang zh), not lang en' in capsys.readouterr().err


@needs_corpus
def test_the_landmark_split_of_mandarin_examples_is_the_english_one():
    for task in ('single', 'multi'):
        en, zh = ({e.id: (e, s) for e, s in folds.examples_of(task, 'l', lang=lang)}
                  for lang in ('en', 'zh'))
        split = [metrics.result(task, i, 'l', e.goal, e.goal, e, s[0], lang)['landmark']
                 for lang, found in (('en', en), ('zh', zh)) for i, (e, s) in found.items()]
        assert split[:len(en)] == split[len(en):] and 0 < sum(split[:len(en)]) < len(en)


@needs_corpus
def test_a_region_split_training_is_validated_and_evaluated_on_its_region(tmp_path, capsys):
    out = tmp_path / 'l'
    assert cli.main(['train', '--protocol', 'vdev', '--held-out', 'l', '--out', str(out), '--members', '1',
                     '--epochs', '1', '--limit', '30', '--hidden', '8', '--emb', '8',
                     '--validation-split', 'region', '--quiet']) == 0
    *_, meta = checkpoint.load_member(out / 'member-00.pt')
    assert meta['options']['validation_split'] == 'region' == meta['validation_split']
    tr, va = (part[:30] for part in folds.fold_data('vdev', 'l', 0, validation_split='region'))
    assert meta['validation'] == len(folds.without_copies_of(va, tr))
    capsys.readouterr()
    predictions = tmp_path / 'valid.jsonl'
    assert cli.main(['evaluate', '--models', str(out), '--map', 'l', '--split', 'validation', '--predictions',
                     str(predictions), '--json']) == 0
    region = folds.validation(meta)
    assert json.loads(capsys.readouterr().out)['n'] == len(region) > 100
    assert [json.loads(line)['id'] for line in open(predictions)] == [e.id for e, _ in region]
    paragraphs = ['evaluate', '--models', str(out), '--map', 'l', '--split', 'validation', '--task', 'multi']
    assert cli.main([*paragraphs, '--segmentation', 'joined', '--json']) == 0
    assert json.loads(capsys.readouterr().out)['n'] == len(folds.validation(meta, 'multi')) > 10
    with pytest.raises(SystemExit):
        cli.main([*paragraphs, '--segmentation', 'planner', '--json'])
    assert '--segmentation gold or joined' in capsys.readouterr().err
