"""The report's measurements: every evaluation it runs (in a process pool), as a JSON-ready dict."""
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import torch

from law_nav import ablations, evaluate, train
from law_nav import progress as progress_bar
from law_nav.checkpoint import load_member
from law_nav.corpus import MAPS
from law_nav.report.plan import (
    ABLATION_RUNS,
    FOUR_HEADINGS,
    HEADLINE,
    MAIN_START,
    MANDARIN,
    MANDARIN_SETTINGS,
    OTHER_START,
    PROTOCOLS,
    ROBUSTNESS,
    SETTINGS,
    SPEAKER_RUNS,
    TASKS,
    model_folder,
    pct,
    speaker_folder,
)


def command(models, protocol, task, decode, members, limit, start=MAIN_START, lang='en', spoken=False):
    """The ``law-nav evaluate`` command line that reproduces one measurement."""
    cmd = f'law-nav evaluate --models {models}/{model_folder(protocol, lang)} --task {task} --decode {decode}'
    cmd += ' --beam 10' if decode == 'beam' else ''
    cmd += f' --members {members}' if members else ''
    cmd += f' --start {start}' if task == 'multi' else ''   # evaluate's default start has changed
    cmd += f' --lang {lang}' if lang != 'en' else ''
    cmd += f' --speaker {models}/{speaker_folder(protocol, lang)} --speaker-weight sweep' if spoken else ''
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
                          speaker_weight='sweep')
    return {**r, 'protocol': protocol, 'command': command(*job),
            'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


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
                          speaker_weight='sweep')
    return {**r, 'protocol': 'vdev', 'command': robustness_command(*job),
            'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


def headline_command(models, follower, spoken, split, reorient, task, limit):
    """The ``law-nav evaluate`` command line of one headline measurement."""
    cmd = f'law-nav evaluate --models {models}/{follower} --task {task} --decode beam --beam 10'
    cmd += f' --split {split}' if split != 'test' else ''
    cmd += f' --speaker {models}/{spoken} --speaker-weight auto' if spoken else ''
    return cmd + f' --reorient {reorient} --start-heading all' + \
        (f' --limit {limit}' if limit else '') + ' --json'


def run_headline(job):
    """One headline evaluation (a pool task); ``job`` is a ``plan.HEADLINE`` row with models and limit."""
    models, where, follower, spoken, split, reorient, task, limit = job
    torch.set_num_threads(1)
    r = evaluate.evaluate(Path(models) / follower, task, 'beam', 10, MAPS, limit, heading='all',
                          speakers=Path(models) / spoken if spoken else None, speaker_weight='auto',
                          split=split, reorient=reorient)
    return {**r, 'where': where, 'follower': follower, 'reorient': reorient,
            'command': headline_command(models, follower, spoken, split, reorient, task, limit),
            'measured': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


def measure_headline(models, limit=None, jobs=1):
    """The headline runs (``plan.HEADLINE``) whose models are under ``models``, in order."""
    todo = [(str(models), *h, limit) for h in HEADLINE
            if (Path(models) / h[1]).is_dir() and (h[2] is None or (Path(models) / h[2]).is_dir())]
    with ProcessPoolExecutor(jobs) as pool:
        return list(progress_bar.bar(pool.map(run_headline, todo), 'headline', total=len(todo), unit='run'))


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
    full = ablations.ABLATIONS[0]    # and the full model cut to the ablations' ensemble size
    cut = {n for a in present for n in ablations.sizes(models, a) if n > 1} - ablations.sizes(models, full) \
        if trained(Path(models) / 'vdev') else set()
    todo += [(str(models), 'vdev', t, 'beam', n, limit, st, 'en', False)
             for n in sorted(cut) for t, st in ABLATION_RUNS]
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
            if r['protocol'] in PROTOCOLS and r['members'] in (None, 1):
                runs.append(r)
            else:   # an ablation's, or the full model's at an ablation's size
                abl.setdefault(r['protocol'], []).append(r)
    alone.update({p: evaluate.member_accuracies(Path(models) / p, MAPS, limit) for p in protocols})
    table2 = measure_ablations(models, present, abl, limit, previous)
    runs.sort(key=lambda r: PROTOCOLS.index(r['protocol']))
    alone = {p: alone[p] for p in PROTOCOLS if p in alone}
    folds = {}
    for protocol in [model_folder(p, lang) for lang in ('en', MANDARIN) for p in PROTOCOLS + ('default',)] + \
            [FOUR_HEADINGS]:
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
            'headline': measure_headline(models, limit, jobs) if 'vdev' in protocols else
            (previous or {}).get('headline', []),
            'torch': torch.__version__, 'date': time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}


def trained(folder):
    """Whether every per-map fold of ``folder`` has member files."""
    return all(any((folder / m).glob('member-*.pt')) for m in MAPS)


def ablation_protocol(ablation):
    """The folder of an ablation under --models, as evaluate's --models takes it."""
    return f'{ablations.FOLDER}/{ablation.key}'


def measure_ablations(models, present, runs, limit, previous=None):
    """{key: entry} of Table 2: evaluated ``present`` ablations, the others from ``previous``.

    The full model's entry holds its runs cut to the ablations' ensemble size (``--members N``). An
    ablation's entry has ``status`` ({map: checkpoints | log | missing}), ``folds`` (what each fold's
    fold.json says: members, chosen epochs, options) and, once evaluated, ``runs``,
    ``member_accuracy`` and ``measured``.
    """
    now = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    out = {ablations.FULL: {'runs': runs['vdev'], 'measured': now} if 'vdev' in runs else
           (previous or {}).get('ablations', {}).get(ablations.FULL, {})}
    for a in ablations.ABLATIONS[1:]:
        entry = dict((previous or {}).get('ablations', {}).get(a.key, {}))
        if a in present:
            entry = {'runs': runs.get(ablation_protocol(a), []),
                     'member_accuracy': evaluate.member_accuracies(Path(models) / ablation_protocol(a),
                                                                   MAPS, limit),
                     'measured': now, 'limit': limit}
        entry['status'] = ablations.status(models, a)
        entry['folds'] = {}
        for name in MAPS:
            record = ablations.fold_record(ablations.folder(models, a) / name)
            if record is not None:
                entry['folds'][name] = {'members': len(record['members']),
                                        'epochs': [m['epoch'] for m in record['members']],
                                        'differs': recipe_differences(models, a, name)}
        out[a.key] = entry
    return out


def recipe_differences(models, ablation, name):
    """Options of the ablation's fold that differ from the full model's fold, switches aside."""
    mine = ablations.fold_record(ablations.folder(models, ablation) / name)
    full = ablations.recipe(models, name)
    if mine is None or full is None:
        return {}
    skip = {k for k, _ in ablation.switches} | {'members', 'threads'}
    theirs = mine['options']
    default = {a.dest: a.default for a in train.options()._actions}   # an option newer than a record

    def value(options, k):   # an option newer than a record: its default; one since removed: off
        return options.get(k, default.get(k)) if k in default else options.get(k) or None
    return {k: value(theirs, k) for k in sorted(set(theirs) | set(full))
            if k not in skip and value(theirs, k) != value(full, k)}
