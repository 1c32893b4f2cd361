"""``law-nav report``: regenerate docs/RESULTS.md (and docs/results.json) from the shipped models.

Every number is measured here by ``law_nav.evaluate`` on the models under --models; the paper's
numbers and the other systems are quoted from Mei, Bansal & Walter (AAAI 2016), Tables 1 and 3.
Where ``<models>/vdev-zh`` (or ``vtest-zh``) exists, the Mandarin models trained with
``law-nav train --lang zh`` are measured too and shown beside English. Where ``<models>/vdev-speaker``
(or ``vdev-zh-speaker``) exists, the beam is also reranked by those speakers (``law-nav evaluate
--speaker DIR --speaker-weight auto``: the weight chosen on each fold's validation split).
"""
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import torch

from law_nav import ablations, corpus, evaluate, folds
from law_nav import progress as progress_bar
from law_nav.checkpoint import load_member
from law_nav.corpus import MAPS

OTHERS = [('Chen & Mooney (2011)', 54.40, 16.18), ('Chen (2012)', 57.28, 19.18),
          ('Kim & Mooney (2012)', 57.22, 20.17), ('Kim & Mooney (2013)', 62.81, 26.57),
          ('Artzi & Zettlemoyer (2013)', 65.28, 31.93), ('Artzi, Das & Petrov (2014)', 64.36, 35.44),
          ('Andreas & Klein (2015)', 59.60, None)]
PAPER = {('vdev', 'beam'): (69.98, 26.07), ('vtest', 'beam'): (71.05, 30.34),
         ('vdev', 'greedy'): (68.05, 23.93), ('vtest', 'greedy'): (70.56, 27.91)}
PAPER_WITHIN = {'single': (71.73, 86.62, 92.86, 95.74), 'multi': (26.07, 42.88, 59.54, 72.08)}
PROTOCOLS = ('vdev', 'vtest')
README_START, README_END = '<!-- law-nav report: table 1 -->', '<!-- /law-nav report -->'
TASKS = ('single', 'multi')
SETTINGS = [('greedy', 1), ('beam', 1), ('greedy', None), ('beam', None)]   # (decode, members)
MAIN_START = folds.STARTS[0]   # multi's headline start: the paragraph's own first pose (strict)
OTHER_START = 'sentence'          # multi is also measured from its first sentence's start
MANDARIN = 'zh'             # <models>/<protocol>-zh holds the Mandarin folds
SPEAKER = 'speaker'         # <models>/<model folder>-speaker holds the speakers of those folds
SPEAKER_RUNS = (('single', MAIN_START), ('multi', MAIN_START))   # beam 10, weight chosen on validation
MANDARIN_SETTINGS = [('single', 'greedy', MAIN_START), ('single', 'beam', MAIN_START),
                     ('multi', 'greedy', MAIN_START), ('multi', 'beam', MAIN_START),
                     ('multi', 'beam', OTHER_START)]   # (task, decode, start), whole ensembles
CHEN_2012_CHINESE = ('Chen (2012) also trained his lexicon learner on this Chinese translation (with '
                     'a word segmenter; the paper\'s abstract says so), but its Chinese numbers were '
                     'not available to us: a search of stored copies of the paper (ACL 2012, pages '
                     '430-439) found only its abstract and introduction, so none are quoted here.')


def pct(x):
    """A fraction as a percentage with two decimals."""
    return '–' if x is None else f'{100 * x:.2f}'


def model_folder(protocol, lang='en'):
    """The model folder (under --models) of ``protocol`` in language ``lang``: vdev, vdev-zh, ..."""
    return protocol if lang == 'en' else f'{protocol}-{lang}'


def speaker_folder(protocol, lang='en'):
    """The speakers' folder (under --models) of the follower folder ``model_folder(protocol, lang)``."""
    return f'{model_folder(protocol, lang)}-{SPEAKER}'


def command(models, protocol, task, decode, members, limit, start=MAIN_START, lang='en', spoken=False):
    """The ``law-nav evaluate`` command line that reproduces one measurement."""
    cmd = f'law-nav evaluate --models {models}/{model_folder(protocol, lang)} --task {task} --decode {decode}'
    cmd += ' --beam 10' if decode == 'beam' else ''
    cmd += f' --members {members}' if members else ''
    cmd += f' --start {start}' if task == 'multi' else ''   # evaluate's default start has changed
    cmd += f' --lang {lang}' if lang != 'en' else ''
    cmd += f' --speaker {models}/{speaker_folder(protocol, lang)} --speaker-weight auto' if spoken else ''
    return cmd + (f' --limit {limit}' if limit else '') + ' --json'


def speakers_of(models, protocol, lang, spoken):
    """The speakers' folder to rerank with (``spoken``), else None."""
    return Path(models) / speaker_folder(protocol, lang) if spoken else None


def run(job):
    """One evaluation (a pool task): (models, protocol, task, decode, members, limit, start, lang, spoken)."""
    models, protocol, task, decode, members, limit, start, lang, spoken = job
    torch.set_num_threads(1)
    r = evaluate.evaluate(Path(models) / model_folder(protocol, lang), task, decode, 10, MAPS, limit, members,
                          start=start, lang=lang, speakers=speakers_of(models, protocol, lang, spoken),
                          speaker_weight='auto')
    return {**r, 'protocol': protocol, 'command': command(*job),
            'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


# Start-heading robustness and the planner's segmentation (vDev, whole ensembles, strict multi):
# (task, decode, start heading, segmentation, reranked by the speakers); the last two need vdev-speaker
ROBUSTNESS = [('single', 'greedy', 'all', 'gold', False), ('single', 'beam', 'all', 'gold', False),
              ('multi', 'beam', 'all', 'gold', False), ('multi', 'beam', 'convention', 'planner', False),
              ('single', 'beam', 'all', 'gold', True), ('multi', 'beam', 'all', 'gold', True)]


def robustness_command(models, task, decode, heading, segmentation, spoken, limit):
    """The ``law-nav evaluate`` command line of one robustness measurement."""
    cmd = command(models, 'vdev', task, decode, None, limit, spoken=spoken).removesuffix(' --json')
    cmd += f' --start-heading {heading}' + (f' --segmentation {segmentation}' if task == 'multi' else '')
    return cmd + ' --json'


def run_robustness(job):
    """One robustness evaluation (a pool task): (models, task, decode, heading, segm., spoken, limit)."""
    models, task, decode, heading, segmentation, spoken, limit = job
    torch.set_num_threads(1)
    r = evaluate.evaluate(Path(models) / 'vdev', task, decode, 10, MAPS, limit, heading=heading,
                          segmentation=segmentation, speakers=speakers_of(models, 'vdev', 'en', spoken),
                          speaker_weight='auto')
    return {**r, 'protocol': 'vdev', 'command': robustness_command(*job),
            'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


ABLATION_RUNS = (('single', MAIN_START), ('multi', MAIN_START), ('multi', OTHER_START))   # beam 10


def measure(models, limit=None, jobs=1, protocols=PROTOCOLS, previous=None,
            progress=lambda line: progress_bar.write(line, sys.stdout)):
    """Run the report's evaluations of ``protocols`` (``jobs`` processes); return a JSON-ready dict.

    Runs of the other protocols are taken from ``previous`` (an earlier report's JSON), and so are
    those of a protocol whose checkpoints are not all here (models/vtest ships only its training
    logs), with its section-7 rows. So are the Table 2 ablations whose checkpoints are not all here;
    those that are are evaluated.
    """
    protocols = tuple(p for p in protocols if trained(Path(models) / p))
    todo = [(str(models), p, t, d, m, limit, MAIN_START, 'en', False)
            for p in protocols for t in TASKS for d, m in SETTINGS]
    todo += [(str(models), p, 'multi', d, None, limit, OTHER_START, 'en', False)
             for p in protocols for d in ('greedy', 'beam')]
    todo += [(str(models), p, t, d, None, limit, st, MANDARIN, False) for p in protocols
             if (Path(models) / model_folder(p, MANDARIN)).is_dir() for t, d, st in MANDARIN_SETTINGS]
    todo += [(str(models), p, t, 'beam', None, limit, st, lang, True) for p in protocols
             for lang in ('en', MANDARIN) if (Path(models) / speaker_folder(p, lang)).is_dir()
             for t, st in SPEAKER_RUNS]
    present = [a for a in ablations.ABLATIONS[1:]
               if set(ablations.status(models, a).values()) == {'checkpoints'}]
    todo += [(str(models), ablation_protocol(a), t, 'beam', None, limit, st, 'en', False)
             for a in present for t, st in ABLATION_RUNS]
    runs = [r for r in (previous or {}).get('runs', []) if r['protocol'] not in protocols]
    alone = {p: a for p, a in (previous or {}).get('member_accuracy', {}).items() if p not in protocols}
    abl = {}
    spoken = (Path(models) / speaker_folder('vdev')).is_dir()
    robust = [(str(models), *r, limit) for r in ROBUSTNESS if 'vdev' in protocols and (spoken or not r[-1])]
    with ProcessPoolExecutor(jobs) as pool:
        robustness = list(progress_bar.bar(pool.map(run_robustness, robust), 'robustness', total=len(robust),
                                           unit='run')) or (previous or {}).get('robustness', [])
        for r in progress_bar.bar(pool.map(run, todo), 'evaluations', total=len(todo), unit='run'):
            progress(f'{r["protocol"]} {r["lang"]} {r["task"]} {r["decode"]} members={r["members"] or "all"} '
                     f'start={r["start"]}{" +speaker" if "speaker" in r else ""}: '
                     f'{pct(r["accuracy"])} ({r["seconds"]:.0f}s)')
            if r['protocol'] in PROTOCOLS:
                runs.append(r)
            else:
                abl.setdefault(r['protocol'], []).append(r)
    alone.update({p: evaluate.member_accuracies(Path(models) / p, MAPS, limit) for p in protocols})
    table2 = measure_ablations(models, present, abl, limit, previous)
    runs.sort(key=lambda r: PROTOCOLS.index(r['protocol']))
    alone = {p: alone[p] for p in PROTOCOLS if p in alone}
    folds = {}
    for protocol in [model_folder(p, lang) for lang in ('en', MANDARIN) for p in PROTOCOLS + ('default',)]:
        for name in (MAPS if not protocol.startswith('default') else ('',)):
            folder = Path(models) / protocol / name
            files = sorted(folder.glob('member-*.pt'))
            if not files:
                continue
            metas = [load_member(f)[3] for f in files]
            log = [json.loads(line) for line in open(folder / 'train.jsonl')] if \
                (folder / 'train.jsonl').exists() else []
            folds[f'{protocol}/{name}'.rstrip('/')] = {
                'members': len(files), 'bytes': sum(f.stat().st_size for f in files),
                'train': metas[0]['train'], 'validation': metas[0]['validation'],
                'epochs': [m['epoch'] for m in metas], 'valid_accuracy': [m['valid_accuracy'] for m in metas],
                'train_seconds': metas[0]['train_seconds'], 'epochs_run': len(log),
                'options': metas[0]['options']}
    folds.update({k: {**f, 'shipped': False} for k, f in (previous or {}).get('folds', {}).items()
                  if k.split('/')[0] in PROTOCOLS and k.split('/')[0] not in protocols and k not in folds})
    return {'runs': runs, 'member_accuracy': alone, 'folds': folds, 'limit': limit, 'ablations': table2,
            'robustness': robustness,
            'torch': torch.__version__, 'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


def trained(folder):
    """Whether every per-map fold of ``folder`` has member files."""
    return all(any((folder / m).glob('member-*.pt')) for m in MAPS)


def ablation_protocol(ablation):
    """The folder of an ablation under --models, as evaluate's --models takes it."""
    return f'{ablations.FOLDER}/{ablation.key}'


def measure_ablations(models, present, runs, limit, previous=None):
    """{key: entry} of Table 2: evaluated ``present`` ablations, the others from ``previous``.

    An entry has ``status`` ({map: checkpoints | log | missing}), ``folds`` (what each fold's
    fold.json says: members, chosen epochs, options) and, once evaluated, ``runs``,
    ``member_accuracy`` and ``measured``.
    """
    out = {}
    for a in ablations.ABLATIONS[1:]:
        entry = dict((previous or {}).get('ablations', {}).get(a.key, {}))
        if a in present:
            entry = {'runs': runs.get(ablation_protocol(a), []),
                     'member_accuracy': evaluate.member_accuracies(Path(models) / ablation_protocol(a),
                                                                   MAPS, limit),
                     'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime()), 'limit': limit}
        entry['status'] = ablations.status(models, a)
        entry['folds'] = {}
        for name in MAPS:
            record = ablations.fold_record(ablations.folder(models, a) / name)
            if record is not None:
                entry['folds'][name] = {'members': len(record['members']),
                                        'epochs': [m['epoch'] for m in record['members']],
                                        'differs': ablations.recipe_differences(models, a, name)}
        out[a.key] = entry
    return out


def find(results, protocol, task, decode, members, start=MAIN_START, lang='en', spoken=False):
    """The run with these settings (``spoken``: reranked by the speakers).

    Runs from before ``--start`` started multi at the paragraph's path; runs from before ``--lang``
    are English.
    """
    return next(r for r in results['runs'] if (r['protocol'], r['task'], r['decode'], r['members'])
                == (protocol, task, decode, members) and r.get('lang', 'en') == lang
                and (task == 'single' or r.get('start', 'paragraph') == start) and ('speaker' in r) == spoken)


def reranked(results, lang='en'):
    """The protocols that have speaker-reranked runs in ``lang``, in order."""
    return [p for p in measured(results, lang) if any(r['protocol'] == p and r.get('lang', 'en') == lang
                                                      and 'speaker' in r for r in results['runs'])]


def gap(results, protocol, task):
    """Our beam-10 ensemble accuracy minus the paper's, in points."""
    ours = 100 * find(results, protocol, task, 'beam', None)['accuracy']
    return ours - PAPER[(protocol, 'beam')][TASKS.index(task)]


def measured(results, lang='en'):
    """The protocols that have runs in ``lang``, in order."""
    return [p for p in PROTOCOLS if any(r['protocol'] == p and r.get('lang', 'en') == lang
                                        for r in results['runs'])]


def table1(results):
    """Table 1 rows: the other systems, the paper's model, ours (markdown lines)."""
    out = ['| method | single-sentence | multi-sentence |', '|---|---|---|']
    out += [f'| {name} | {s:.2f} | {"–" if m is None else f"{m:.2f}"} |' for name, s, m in OTHERS]
    for protocol in PROTOCOLS:
        s, m = PAPER[(protocol, 'beam')]
        out.append(f'| Mei et al. 2016 ({protocol}, paper) | {s:.2f} | {m:.2f} |')
    for protocol in measured(results):
        s, m = (find(results, protocol, t, 'beam', None)['accuracy'] for t in TASKS)
        out.append(f'| **this repository ({protocol})** | **{pct(s)}** | **{pct(m)}** |')
    for protocol in reranked(results):
        s, m = (find(results, protocol, t, 'beam', None, spoken=True)['accuracy'] for t in TASKS)
        out.append(f'| **this repository ({protocol}) + speaker reranking** | **{pct(s)}** | **{pct(m)}** |')
    for protocol in measured(results, MANDARIN):
        s, m = (find(results, protocol, t, 'beam', None, lang=MANDARIN)['accuracy'] for t in TASKS)
        out.append(f'| **this repository ({protocol}, Mandarin)** | **{pct(s)}** | **{pct(m)}** |')
    for protocol in reranked(results, MANDARIN):
        s, m = (find(results, protocol, t, 'beam', None, lang=MANDARIN, spoken=True)['accuracy']
                for t in TASKS)
        out.append(f'| **this repository ({protocol}, Mandarin) + speaker reranking** | **{pct(s)}** | '
                   f'**{pct(m)}** |')
    return out


def mandarin(results):
    """Section lines: Mandarin beside English, per protocol and setting (empty without Mandarin runs)."""
    protocols = measured(results, MANDARIN)
    if not protocols:
        return []
    out = ['', '## 1a. Mandarin instructions beside English', '',
           'The same models trained on the corpus\'s Mandarin translation (SingleSentence_Mandarin.xml, '
           'Paragraph_Mandarin.xml: the same ids, maps and paths) with `law-nav train --lang zh`: one token '
           'per character, Latin letters and digits kept as words, no word segmenter. Whole ensembles; '
           'members per fold in section 7. Paragraph_Mandarin.xml leaves five paragraph texts empty '
           '(274, 418, 935, 1247, 1385; the last four have no segmented sentences, so multi counts them '
           'as misses in Mandarin) and twelve shorter than their translated sentences; multi with the '
           'gold segmentation reads the sentences, which are all translated.', '',
           '| protocol | task | decoding | paragraph start | English | Mandarin | Mandarin - English |',
           '|---|---|---|---|---|---|---|']
    for protocol in protocols:
        settings = [(*s, False) for s in MANDARIN_SETTINGS]
        settings += [(t, 'beam', st, True) for t, st in SPEAKER_RUNS
                     if protocol in reranked(results, MANDARIN)]
        for task, decode, start, spoken in settings:
            zh = find(results, protocol, task, decode, None, start, MANDARIN, spoken)['accuracy']
            try:
                en = find(results, protocol, task, decode, None, start, spoken=spoken)['accuracy']
            except StopIteration:
                en = None
            diff = '–' if en is None else f'{100 * (zh - en):+.2f}'
            out.append(f'| {protocol} | {task} | {decode}{" 10" if decode == "beam" else ""}'
                       f'{" + speaker" if spoken else ""} | '
                       f'{start if task == "multi" else ""} | {pct(en)} | {pct(zh)} | {diff} |')
    return out + ['', CHEN_2012_CHINESE]


def speaker_section(results):
    """Section 1c: the beam reranked by the speakers, beside the beam alone (empty without them)."""
    rows = [(p, lang) for lang in ('en', MANDARIN) for p in reranked(results, lang)]
    if not rows:
        return []
    out = ['', '### 1c. Pragmatic reranking with a speaker', '',
           'A speaker P(words | route) trained on the same fold (`law-nav train-speaker`; '
           '`law_nav.speaker`) rescores the beam\'s final routes: the route maximising (1 - W) follower '
           '+ W speaker log-probability wins (Fried, Andreas & Klein 2018). W (and whether the speaker is '
           'taken per word) is chosen on each fold\'s validation split, never on the test map '
           '(`--speaker-weight auto`). Whole ensembles; ± is the binomial standard error.', '',
           '| protocol | language | task | beam 10 alone | + speaker | chosen W per test map |',
           '|---|---|---|---|---|---|']
    for protocol, lang in rows:
        for task, start in SPEAKER_RUNS:
            alone = find(results, protocol, task, 'beam', None, start, lang)
            spoken = find(results, protocol, task, 'beam', None, start, lang, spoken=True)
            chosen = ', '.join(f'{m} {c["weight"]} ({c["norm"]})'
                               for m, c in spoken['speaker']['maps'].items())
            out.append(f'| {protocol} | {corpus.language(lang).name} | {task} | '
                       f'{pct(alone["accuracy"])} ± {pct(alone["stderr"])} | '
                       f'{pct(spoken["accuracy"])} ± {pct(spoken["stderr"])} | {chosen} |')
    return out


def update_readme(path, results):
    """Replace the text between README's results markers by Table 1 (no-op without the markers)."""
    text = Path(path).read_text()
    if README_START not in text or README_END not in text:
        return False
    head, rest = text.split(README_START, 1)
    body = '\n'.join(['', *table1(results), '']) + '\n'
    Path(path).write_text(head + README_START + body + README_END + rest.split(README_END, 1)[1])
    return True


def render(results, models='models'):
    """Markdown for docs/RESULTS.md."""
    out = ['# Results', '',
           f'Generated by `law-nav report --models {models}` on {results["date"]} '
           f'(torch {results["torch"]}). '
           'Accuracies in %. Every measured number below is reproduced by the `law-nav evaluate` command '
           'listed with it (section 8); paper numbers are quoted from Mei, Bansal & Walter (AAAI 2016).', '']
    if results['limit']:
        out += [f'**Smoke run: only the first {results["limit"]} examples per map.**', '']
    out += ['## 1. Table 1: overall accuracy (beam 10, whole ensembles; members per fold in section 7)',
            ''] + table1(results)
    gaps = [f'{p} ' + ', '.join(f'{t} {gap(results, p, t):+.2f}' for t in TASKS) for p in measured(results)]
    out += ['', 'Gap to the paper (ours - paper, points): ' + '; '.join(gaps) + '.']
    out += mandarin(results)
    out += robustness_section(results)
    out += speaker_section(results)
    out += ['', '## 2. Greedy vs beam, one model vs the ensemble', '',
            '| protocol | models | decoding | single | multi | paper single | paper multi |',
            '|---|---|---|---|---|---|---|']
    for protocol in measured(results):
        for decode, members in SETTINGS:
            s, m = (find(results, protocol, t, decode, members)['accuracy'] for t in TASKS)
            paper = PAPER[(protocol, decode)] if members is None else ('', '')
            label = 'member-00 alone' if members == 1 else f'ensemble of {results_members(results, protocol)}'
            out.append(f'| {protocol} | {label} | {decode}{" 10" if decode == "beam" else ""} | {pct(s)} | '
                       f'{pct(m)} | {paper[0]} | {paper[1]} |')
    out += ['', 'Every member alone (greedy, single-sentence), mean ± sd over the members: ' + ', '.join(
        f'{p} {100 * mean(a):.2f} ± {100 * sd(a):.2f} (min {100 * min(a):.2f}, max {100 * max(a):.2f})'
        for p, a in results['member_accuracy'].items()) + '.', '']
    out += ['### Where a paragraph starts', '',
            'Every paragraph starts with an unknown heading (-1), which is resolved as h - 90 from the first '
            'known heading h that follows it. Multi above is **strict**: each of the 706 paragraphs starts '
            'at the first pose of its own Paragraph.xml path (`--start paragraph`). The authors\' data '
            'starts a paragraph where its first sentence starts (NeuralWalker\'s paragraph `cleanpath` is '
            'the concatenation of its sentences\' paths; `--start sentence`): 122 of the 702 segmented '
            'paragraphs then start differently (110 in the heading only, 12 in a later cell because their '
            'first sentence was discarded from the corpus, which hands the model part of the route). '
            'Either way success is the final x, y of the paragraph\'s own path.', '',
            '| protocol | decoding (ensemble) | multi, strict (the paragraph path\'s start) | '
            'multi from the first sentence\'s start | paper |', '|---|---|---|---|---|']
    for protocol in measured(results):
        for decode in ('greedy', 'beam'):
            a, b = (find(results, protocol, 'multi', decode, None, st)['accuracy']
                    for st in (MAIN_START, OTHER_START))
            out.append(f'| {protocol} | {decode}{" 10" if decode == "beam" else ""} | {pct(a)} | {pct(b)} | '
                       f'{PAPER[(protocol, decode)][1]} |')
    out += ['', '## 3. Table 3: fraction within d halls of the goal (vDev, beam 10, ensemble)', '',
            '| task | | d = 0 | d = 1 | d = 2 | d = 3 |', '|---|---|---|---|---|---|']
    for task in TASKS:
        if 'vdev' in measured(results):
            within = find(results, 'vdev', task, 'beam', None)['within']
            out.append(f'| {task} | ours | ' + ' | '.join(pct(within[str(d)]) for d in range(4)) + ' |')
        out.append(f'| {task} | paper | ' + ' | '.join(f'{v:.2f}' for v in PAPER_WITHIN[task]) + ' |')
    out += ['', 'd counts halls between the final and the gold node, ignoring the heading (so d = 0 for '
            'single sentences is at least the strict accuracy).', '',
            '## 4. Per test map (beam 10, ensemble)', '',
            '| protocol | task | ' + ' | '.join(MAPS) + ' | all |', '|---|---|' + '---|' * (len(MAPS) + 1)]
    for protocol in measured(results):
        for task in TASKS:
            r = find(results, protocol, task, 'beam', None)
            out.append(f'| {protocol} | {task} | ' + ' | '.join(
                f'{pct(r["per_map"][m]["accuracy"])} (n={r["per_map"][m]["n"]})' for m in MAPS
                if m in r['per_map']) + f' | {pct(r["accuracy"])} (n={r["n"]}) |')
    out += [''] + table2(results, models) + [''] + figures_section(results.get('figures', []))
    out += ['', '## 7. Shipped models and training', '',
            '| folder | members | train / selection sentences | chosen epochs | selection-set accuracy '
            '(mean) | training time | size |', '|---|---|---|---|---|---|---|']
    for name, f in results['folds'].items():
        shipped = f.get('shipped', True)
        size = f'{f["bytes"] / 2 ** 20:.1f} MiB' if shipped else 'not shipped'
        out.append(f'| models/{name}{"" if shipped else " (training log only)"} | {f["members"]} | '
                   f'{f["train"]} / {f["validation"]} | '
                   f'{min(f["epochs"])}–{max(f["epochs"])} of {f["epochs_run"]} | '
                   f'{100 * mean(f["valid_accuracy"]):.2f} | {f["train_seconds"] / 60:.1f} min | '
                   f'{size} |')
    total = sum(f['bytes'] for f in results['folds'].values() if f.get('shipped', True))
    groups = {}
    for name, f in results['folds'].items():
        options = {'mirror': False, **f['options']}     # models from before --mirror did not mirror
        groups.setdefault(name.split('/')[0], {k: v for k, v in options.items()
                                               if k not in ('protocol', 'held_out')})
    out += ['', f'All models: {total / 2 ** 20:.1f} MiB. Training options of the first fold of each '
            'folder (the others differ at most in members and epochs, as listed): ' +
            '; '.join(f'models/{g}: `{json.dumps(o)}`' for g, o in groups.items()) + '. '
            'Train counts include the mirror images where mirror is true. '
            'The selection set is the validation split (vdev, default) or the test map (vtest). '
            'Training time is the wall clock of one batched run that trains all members of a fold '
            'together on 1 CPU thread (the machine was shared).', '',
            'Protocols. **vDev**: each fold holds out one map; the other two maps are split 90/10 '
            'into train/validation **by paragraph** (seeded), so the many repeated sentences of a paragraph '
            'never straddle the split; each member keeps its epoch of best greedy validation accuracy. '
            '**vTest**: train on all of both other maps and pick each member\'s stopping epoch by its '
            'greedy accuracy on the test map (the paper\'s second protocol). **default**: all three maps, '
            '90/10 paragraph split; the planner\'s default ensemble (no held-out map, so no test score).',
            '', 'Tasks. single: the 3,237 sentences of SingleSentence.xml from their start pose (unknown '
            'start heading resolved as h - 90, the authors\' convention); success = exact final pose. '
            'multi: all 706 paragraphs of Paragraph.xml, executed sentence by sentence (the 4 without '
            'corpus sentences on their own text, split by the planner\'s splitter) from the first pose of '
            'the paragraph\'s own path (strict; section 2; decoder state reset per sentence; beam '
            'seeded with the previous sentence\'s 10 best, one per end pose); success = final x, y of the '
            'paragraph\'s own gold path.', '',
            '## 8. Commands', '', '| measurement | command | seconds |', '|---|---|---|']
    for r in results['runs']:
        where = f' start={r["start"]}' if r.get('start') not in (None, MAIN_START) else ''
        where += f' lang={r["lang"]}' if r.get('lang', 'en') != 'en' else ''
        out.append(f'| {r["protocol"]} {r["task"]} {r["decode"]} members={r["members"] or "all"}{where}: '
                   f'{pct(r["accuracy"])} | `{r["command"]}` | {r["seconds"]:.0f} |')
    return '\n'.join(out) + '\n'


def robustness_section(results):
    """Section 1b: accuracy from each start heading, strict multi, and the planner's segmentation."""
    runs = {(r['task'], r['decode'], r['heading'], r.get('segmentation'), 'speaker' in r): r
            for r in results.get('robustness', [])}
    if not runs:
        return []
    out = ['', '### 1b. From any start heading (vDev, whole ensembles)', '',
           'Every paragraph and 701 of the 3,237 sentences start with an unknown heading. The corpus '
           'convention starts them at h - 90 for the first known heading h of the route, so their first '
           'gold action is always `right`; here they also start at h, h + 90 and h + 180, and the gold '
           'route gains or loses the turns it then needs (`law-nav evaluate --start-heading`). '
           '"names a landmark": the sentence names a floor, painting, item or wall '
           '(`law_nav.metrics.LANDMARK_WORDS`); the others ("go forward two blocks") leave the heading '
           'to the map. ± is the binomial standard error.', '',
           '| start heading | single, greedy | single, beam 10 | unknown-start sentences, beam 10 | '
           '... naming a landmark | ... naming nothing | strict multi, beam 10 |',
           '|---|---|---|---|---|---|---|']

    def cell(r, n=False):
        if r is None:
            return '–'
        return f'{pct(r["accuracy"])} ± {pct(r["stderr"])}' + (f' (n={r["n"]})' if n else '')

    wanted = (('single', 'greedy', 'all', None, False), ('single', 'beam', 'all', None, False),
              ('multi', 'beam', 'all', 'gold', False))
    greedy, beam, multi = (runs.get(k) for k in wanted)
    groups = ('unknown_start', 'unknown_start_landmark', 'unknown_start_no_landmark')
    for h in folds.HEADINGS[:-1]:
        g, b, m = (r['headings'][h] if r else None for r in (greedy, beam, multi))
        split = [cell(b[k] if b else None, n=True) for k in groups]
        out.append(f'| {h} | {cell(g)} | {cell(b)} | ' + ' | '.join(split) + f' | {cell(m)} |')
    g, b, m = (r['mean_over_headings'] if r else {} for r in (greedy, beam, multi))
    means = [g.get('accuracy'), b.get('accuracy'), *(b.get(k) for k in groups), m.get('accuracy')]
    out.append('| **mean of the four** | ' + ' | '.join(map(pct, means)) + ' |')
    beam, multi_spoken = (runs.get((t, 'beam', 'all', seg, True)) for t, seg in (('single', None),
                                                                                ('multi', 'gold')))
    if beam and multi_spoken:
        b, m = beam['mean_over_headings'], multi_spoken['mean_over_headings']
        means = [b.get('accuracy'), *(b.get(k) for k in groups), m.get('accuracy')]
        out.append('| **mean of the four, + speaker reranking** | | ' + ' | '.join(map(pct, means)) + ' |')
    planner = runs.get(('multi', 'beam', 'convention', 'planner', False))
    if planner and multi:
        gold = multi['headings']['convention']
        change = 100 * (planner['accuracy'] - gold['accuracy'])
        out += ['', 'Multi as a user sends it (the paragraph\'s own text split by the planner\'s splitter, '
                f'`--segmentation planner`, strict start, h - 90): {cell(planner)} on {planner["n"]}, '
                f'against {cell(gold)} with the corpus\'s sentences ({change:+.2f} points).']
    done = '; '.join(f'`{r["command"]}`' for r in runs.values())
    return out + ['', f'Commands: {done}.']


def table2(results, models):
    """Section 5, Table 2: the full model and each ablation, or which folds are not trained yet."""
    out = ['## 5. Table 2: model-component ablations (vDev, beam 10, whole ensembles)', '',
           '| model | members per fold | single | members alone (greedy single), mean ± sd | '
           'multi, strict (the paragraph path\'s start) | multi from the first sentence\'s start | '
           'paper single | paper multi |', '|---|---|---|---|---|---|---|---|']
    entries, untrained = results.get('ablations', {}), []
    for a in ablations.ABLATIONS:
        if a.key == ablations.FULL:
            entry = {'runs': [r for r in results['runs']
                              if r['protocol'] == 'vdev' and r.get('lang', 'en') == 'en'],
                     'member_accuracy': results['member_accuracy'].get('vdev'),
                     'members': results_members(results, 'vdev')}
        else:
            entry = entries.get(a.key, {})
            folds = entry.get('folds', {})
            entry['members'] = '/'.join(str(folds[m]['members']) for m in MAPS if m in folds) or '–'
        runs = {(r['task'], r.get('start') or MAIN_START): r['accuracy'] for r in entry.get('runs', [])
                if r['decode'] == 'beam' and r['members'] is None}
        if not runs:
            missing = [m for m, st in entry.get('status', {}).items() if st != 'checkpoints']
            untrained.append((a, missing))
            out.append(f'| {a.label} | {entry["members"]} | not trained yet | | | | '
                       f'{a.paper[0]:.2f} | {a.paper[1]:.2f} |')
            continue
        alone = entry.get('member_accuracy') or []
        spread = f'{100 * mean(alone):.2f} ± {100 * sd(alone):.2f}' if alone else '–'
        cells = [pct(runs.get(k)) for k in (('single', MAIN_START), ('multi', MAIN_START),
                                            ('multi', OTHER_START))]
        out.append(f'| {a.label} | {entry["members"]} | {cells[0]} | {spread} | {cells[1]} | {cells[2]} | '
                   f'{a.paper[0]:.2f} | {a.paper[1]:.2f} |')
    out += ['', 'Each ablation is the full model\'s vDev recipe with one switch of `law-nav train` changed '
            '(`--aligner high`, `--aligner none`, `--encoder uni`, `--encoder none`), trained on the same '
            'folds and validation splits; "members alone" is each member\'s greedy single-sentence '
            'accuracy, so a difference between two rows smaller than about two of their standard '
            'deviations is within the seed spread. Their checkpoints do not ship (`.gitignore`); their '
            '`train.jsonl` and `fold.json` do, and `law-nav report` evaluates an ablation whenever all its '
            'checkpoints are present, else it keeps the numbers of its previous run (docs/results.json).']
    differs = [(a, m, d) for a in ablations.ABLATIONS[1:]
               for m, f in entries.get(a.key, {}).get('folds', {}).items() if (d := f.get('differs'))]
    if differs:
        out += ['', '**Recipe differences from the full model** (besides the switch): ' + '; '.join(
            f'{a.key}/{m}: `{json.dumps(d)}`' for a, m, d in differs) + '.']
    if untrained:
        out += ['', 'Not trained yet. One command per fold (about 6 minutes per member on one core, so '
                'about an hour per fold with 10 members; `--members 5` halves it; run two folds at a time '
                'on two cores), then `law-nav report`:', '', '```']
        out += [ablations.command(models, a, m) for a, missing in untrained for m in missing]
        out += ['```']
    return out


def figures_section(figures):
    """Section 6: the figures with their captions (paths relative to RESULTS.md)."""
    out = ['## 6. Figures', '']
    if not figures:
        return out + ['No figures in this run (`law-nav report --no-figures`).']
    for f in figures:
        out += [f'**{f["heading"]}** {f["caption"]}', '', f'![{f["heading"]}]({f["file"]})', '']
    return out[:-1]


def results_members(results, protocol):
    """Ensemble size of ``protocol`` (from its first fold)."""
    return results['folds'].get(f'{protocol}/{MAPS[0]}', {}).get('members', '?')


def mean(xs):
    """Arithmetic mean."""
    return sum(xs) / len(xs)


def sd(xs):
    """Sample standard deviation (0 for one value)."""
    m = mean(xs)
    return (sum((x - m) ** 2 for x in xs) / max(len(xs) - 1, 1)) ** 0.5
