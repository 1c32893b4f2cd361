"""``law-nav report`` on tiny trained models: every section, Table 2 from checkpoints or logs, figures."""
import json
import shutil

from conftest import needs_corpus
from PIL import Image

from law_nav import ablations, cli, corpus, rerank
from law_nav.report import plan, render

TINY = ['--members', '2', '--epochs', '2', '--limit', '40', '--hidden', '16', '--emb', '16', '--quiet']


def fit(out, *switches, verb='train'):
    for name in corpus.MAPS:
        assert cli.main([verb, '--protocol', 'vdev', '--held-out', name, '--out', str(out / name), *TINY,
                           *switches]) == 0


def test_a_row_against_the_full_model_of_its_size_in_points_and_in_seed_spread():
    single, strict = ('single', plan.MAIN_START), ('multi', plan.MAIN_START)
    row = ({single: 0.60, strict: 0.20}, [0.55, 0.57, 0.59])           # members' sd 0.02
    full = ({single: 0.65, strict: 0.26}, [0.60, 0.62, 0.64])
    assert render.against(row, full) == '-5.00 / -6.00; -5.00 (-2.5 sd)'
    assert render.against((row[0], [0.5, 0.5]), (full[0], [0.5, 0.5])) == '-5.00 / -6.00; +0.00'
    assert render.against(({single: 0.6}, []), full) == '-5.00 / –'


@needs_corpus
def test_report_has_every_section_table_2_and_the_figures(tmp_path, capsys):
    models = tmp_path / 'models'
    fit(models / 'vdev', '--members', '3')
    fit(models / 'vdev-speaker', '--patience', '1', verb='train-speaker')
    (models / 'vtest').symlink_to(models / 'vdev')
    (models / plan.FOUR_HEADINGS).symlink_to(models / 'vdev')     # the headline's follower
    for name in corpus.MAPS:
        for kind, weight in zip(rerank.KINDS, (0.2, 0.4)):
            rerank.store_weight(models / 'vdev-speaker' / name, kind, {'weight': weight, 'norm': 'sum'})
    fit(models / 'ablations' / 'no-aligner', '--aligner', 'none')
    log_only = models / 'ablations' / 'uni-encoder' / 'grid'          # trained, checkpoints gone
    shutil.copytree(models / 'ablations' / 'no-aligner' / 'grid', log_only)
    for f in log_only.glob('member-*.pt'):
        f.unlink()
    docs = tmp_path / 'docs'
    md, raw, figures = docs / 'RESULTS.md', docs / 'results.json', docs / 'f'
    argv = ['--models', str(models), '--limit', '2', '--out', str(md), '--json-out', str(raw),
            '--readme', str(tmp_path / 'none.md'), '--figures', str(figures)]
    (tmp_path / 'none.md').write_text('no markers\n')
    assert cli.main(['report', *argv]) == 0
    text = md.read_text()
    for n, heading in enumerate(['Table 1', 'Greedy vs beam', 'Table 3', 'Per test map', 'Table 2',
                                 'Figures', 'Shipped models and training', 'Commands'], 1):
        assert f'## {n}. {heading}' in text, heading
    assert '### 1c. Pragmatic reranking with a speaker' in text
    assert text.index('## From any start heading') < text.index('## 1. Table 1')
    headline = {r['where']: r for r in json.loads(raw.read_text())['headline'] if r['task'] == 'multi'}
    assert set(headline) == {w for w, f, *_ in plan.HEADLINE if f == plan.FOUR_HEADINGS}
    for where, r in headline.items():
        assert r['heading'] == 'all' and r['reorient'] == 'unknown' and '--start-heading all' in r['command']
        assert f'| {where} | models/{plan.FOUR_HEADINGS} |' in text
    [test_map] = [r for r in headline.values() if r['split'] == 'test']
    assert all(m['stored'] == {'sentence': {'weight': 0.2, 'norm': 'sum'},
                               'paragraph': {'weight': 0.4, 'norm': 'sum'}}
               for m in test_map['speaker']['maps'].values())
    assert '| **this repository (vdev) + speaker reranking** |' in text
    assert '| **mean of the four, + speaker reranking** | |' in text
    rows = {line.split(' | ')[0][2:]: line for line in text.splitlines() if line.startswith('| ')}
    assert 'not trained yet' not in rows['Full model'] and 'not trained yet' not in \
        rows['No aligner (uniform attention)']
    assert '68.05 | 25.04 |' in rows['No aligner (uniform attention)'] and ' ± ' in rows['Full model']
    assert rows['Full model'].startswith('| Full model | 3 | ')                  # and at the ablations' size
    assert rows['Full model, its first 2 members'].startswith('| Full model, its first 2 members | 2 | ')
    for label in ('High-level aligner (attention over h_j only)', 'Unidirectional encoder',
                  'No encoder (attention over the word embeddings)'):
        assert 'not trained yet' in rows[label]
    commands = [line for line in text.splitlines() if line.startswith('law-nav train ')]
    recipe = '--epochs 2 --hidden 16 --emb 16'                # the full model's own, 5 members
    to_train, trained = commands[:9], commands[9:]
    fresh = [c for c in to_train if 'uni-encoder/grid' not in c]    # never trained: 5 members
    assert len(fresh) == 8 and all(recipe in c and '--limit 40' in c and '--members 5' in c for c in fresh)
    assert f'law-nav train --protocol vdev --held-out jelly --members 5 {recipe} --encoder uni --limit 40 ' \
           f'--out {models}/ablations/uni-encoder/jelly --quiet' in to_train   # the folds still missing ...
    # ... and the one whose checkpoints are gone, as its fold.json records it
    assert set(to_train) - set(fresh) == {trained[-1]}
    assert not any('no-aligner' in c for c in to_train)
    # the trained folds, each as its fold.json records it: no-aligner's three and the log-only one
    assert [c.split(' --out ')[1] for c in trained] == [
        f'{models}/ablations/{k}/{m} --quiet' for k, m in [('no-aligner', 'grid'), ('no-aligner', 'jelly'),
                                                          ('no-aligner', 'l'), ('uni-encoder', 'grid')]]
    assert all(f'--protocol vdev --held-out {m} --members 2 {recipe} --aligner none' in c
               for c, m in zip(trained, corpus.MAPS))
    results = json.loads(raw.read_text())
    spoken = [r for r in results['runs'] if 'speaker' in r]
    assert [(r['protocol'], r['task']) for r in spoken] == [('vdev', 'single'), ('vdev', 'multi')]
    assert all(set(r['speaker']['maps']) == set(corpus.MAPS) and '--speaker-weight sweep' in r['command']
               and f'--speaker {models}/vdev-speaker' in r['command'] for r in spoken)
    assert sum('speaker' in r for r in results['robustness']) == 2
    entry = results['ablations']['no-aligner']
    assert entry['status'] == {m: 'checkpoints' for m in corpus.MAPS} and len(entry['runs']) == 3
    assert len(entry['member_accuracy']) == 2 and entry['folds']['grid']['differs'] == {}
    full = results['ablations']['full']['runs']      # the full model at the ablations' size
    assert [(r['members'], r['task']) for r in full] == [(2, 'single'), (2, 'multi'), (2, 'multi')]
    assert all('--members 2' in r['command'] for r in full)
    single = 100 * (entry['runs'][0]['accuracy'] - full[0]['accuracy'])   # the row against the cut full model
    assert f' | {single:+.2f} / ' in rows['No aligner (uniform attention)']
    assert ' | – | 69.98 |' in rows['Full model']
    assert results['ablations']['uni-encoder']['status']['grid'] == 'log'
    files = {f['file'].split('/')[-1] for f in results['figures']}
    assert {'learning-curves-vdev.png', 'learning-curves-ablations-no-aligner.png'} <= files
    assert any(f.startswith('route-') for f in files) and any(f.startswith('attention-') for f in files)
    for f in results['figures']:
        assert f['file'].startswith('f/') and f'![{f["heading"]}]({f["file"]})' in text
        with Image.open(figures / f['file'].split('/')[-1]) as image:
            assert image.format == 'PNG' and min(image.size) > 300
    # the checkpoints go; the numbers stay, from the previous run, and so do the logs' curves
    for f in (models / 'ablations' / 'no-aligner').glob('*/member-*.pt'):
        f.unlink()
    assert cli.main(['report', *argv, '--from-json']) == 0
    again = json.loads(raw.read_text())['ablations']['no-aligner']
    assert again['runs'] == entry['runs'] and again['status'] == {m: 'log' for m in corpus.MAPS}
    assert '68.05 | 25.04 |' in md.read_text() and 'not trained yet' not in [
        line for line in md.read_text().splitlines() if line.startswith('| No aligner')][0]
    assert ablations.status(models, ablations.ABLATIONS[0]) == {m: 'checkpoints' for m in corpus.MAPS}
    # --headline measures the headline alone: every other number comes from the previous run
    before = json.loads(raw.read_text())
    assert cli.main(['report', *argv, '--headline', '--no-figures']) == 0
    after = json.loads(raw.read_text())
    assert after['runs'] == before['runs'] and after['robustness'] == before['robustness']
    assert [r['accuracy'] for r in after['headline']] == [r['accuracy'] for r in before['headline']]
    assert after['headline'][0]['measured'] >= before['headline'][0]['measured']
    # vtest keeps only its training logs: its numbers and section-7 rows come from the previous run
    (models / 'vtest').unlink()
    for name in corpus.MAPS:
        (models / 'vtest' / name).mkdir(parents=True)
        shutil.copy(models / 'vdev' / name / 'train.jsonl', models / 'vtest' / name)
    before = json.loads(raw.read_text())
    assert cli.main(['report', *argv, '--protocol', 'vtest']) == 0
    after = json.loads(raw.read_text())
    assert [r for r in after['runs'] if r['protocol'] == 'vtest'] == \
        [r for r in before['runs'] if r['protocol'] == 'vtest'] != []
    assert after['member_accuracy']['vtest'] == before['member_accuracy']['vtest']
    assert all(after['folds'][f'vtest/{m}']['shipped'] is False for m in corpus.MAPS)
    assert all(f'| models/vtest/{m} (training log only) |' in md.read_text() for m in corpus.MAPS)
    assert '| **this repository (vtest)** |' in md.read_text()
    capsys.readouterr()
