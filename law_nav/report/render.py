"""docs/RESULTS.md from the measurements (``law_nav.report.measure``): tables, their prose, commands."""
import json
from pathlib import Path

from law_nav import ablations, corpus, folds, train
from law_nav.corpus import MAPS
from law_nav.report import plan, prose

OTHERS = [('Chen & Mooney (2011)', 54.40, 16.18), ('Chen (2012)', 57.28, 19.18),
          ('Kim & Mooney (2012)', 57.22, 20.17), ('Kim & Mooney (2013)', 62.81, 26.57),
          ('Artzi & Zettlemoyer (2013)', 65.28, 31.93), ('Artzi, Das & Petrov (2014)', 64.36, 35.44),
          ('Andreas & Klein (2015)', 59.60, None)]
PAPER = {('vdev', 'beam'): (69.98, 26.07), ('vtest', 'beam'): (71.05, 30.34),
         ('vdev', 'greedy'): (68.05, 23.93), ('vtest', 'greedy'): (70.56, 27.91)}
PAPER_WITHIN = {'single': (71.73, 86.62, 92.86, 95.74), 'multi': (26.07, 42.88, 59.54, 72.08)}
README_START, README_END = '<!-- law-nav report: table 1 -->', '<!-- /law-nav report -->'
HEADLINE_START, HEADLINE_END = '<!-- law-nav report: headline -->', README_END


def find(results, protocol, task, decode, members, start=plan.MAIN_START, lang='en', spoken=False):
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
    return ours - PAPER[(protocol, 'beam')][plan.TASKS.index(task)]


def measured(results, lang='en'):
    """The protocols that have runs in ``lang``, in order."""
    return [p for p in plan.PROTOCOLS if any(r['protocol'] == p and r.get('lang', 'en') == lang
                                        for r in results['runs'])]


def table1(results):
    """Table 1 rows: the other systems, the paper's model, ours (markdown lines)."""
    out = ['| method | single-sentence | multi-sentence |', '|---|---|---|']
    out += [f'| {name} | {s:.2f} | {"–" if m is None else f"{m:.2f}"} |' for name, s, m in OTHERS]
    for protocol in plan.PROTOCOLS:
        s, m = PAPER[(protocol, 'beam')]
        out.append(f'| Mei et al. 2016 ({protocol}, paper) | {s:.2f} | {m:.2f} |')
    for protocol in measured(results):
        s, m = (find(results, protocol, t, 'beam', None)['accuracy'] for t in plan.TASKS)
        out.append(f'| **this repository ({protocol})** | **{plan.pct(s)}** | **{plan.pct(m)}** |')
    for protocol in reranked(results):
        s, m = (find(results, protocol, t, 'beam', None, spoken=True)['accuracy'] for t in plan.TASKS)
        out.append(f'| **this repository ({protocol}) + speaker reranking** | **{plan.pct(s)}** | '
                   f'**{plan.pct(m)}** |')
    for protocol in measured(results, plan.MANDARIN):
        s, m = (find(results, protocol, t, 'beam', None, lang=plan.MANDARIN)['accuracy'] for t in plan.TASKS)
        out.append(f'| **this repository ({protocol}, Mandarin)** | **{plan.pct(s)}** | **{plan.pct(m)}** |')
    for protocol in reranked(results, plan.MANDARIN):
        s, m = (find(results, protocol, t, 'beam', None, lang=plan.MANDARIN, spoken=True)['accuracy']
                for t in plan.TASKS)
        out.append(f'| **this repository ({protocol}, Mandarin) + speaker reranking** | **{plan.pct(s)}** | '
                   f'**{plan.pct(m)}** |')
    return out


def section(title, text, *columns):
    """A section's opening lines: its heading, its prose and the header of its table."""
    return ['', title, '', text, '', '| ' + ' | '.join(columns) + ' |', '|' + '---|' * len(columns)]


def mandarin(results):
    """Section lines: Mandarin beside English, per protocol and setting (empty without Mandarin runs)."""
    protocols = measured(results, plan.MANDARIN)
    if not protocols:
        return []
    out = section('## 1a. Mandarin instructions beside English', prose.MANDARIN, 'protocol', 'task',
                  'decoding', 'paragraph start', 'English', 'Mandarin', 'Mandarin - English')
    for protocol in protocols:
        settings = [(*s, False) for s in plan.MANDARIN_SETTINGS]
        settings += [(t, 'beam', st, True) for t, st in plan.SPEAKER_RUNS
                     if protocol in reranked(results, plan.MANDARIN)]
        for task, decode, start, spoken in settings:
            zh = find(results, protocol, task, decode, None, start, plan.MANDARIN, spoken)['accuracy']
            try:
                en = find(results, protocol, task, decode, None, start, spoken=spoken)['accuracy']
            except StopIteration:
                en = None
            diff = '–' if en is None else f'{100 * (zh - en):+.2f}'
            out.append(f'| {protocol} | {task} | {decode}{" 10" if decode == "beam" else ""}'
                       f'{" + speaker" if spoken else ""} | '
                       f'{start if task == "multi" else ""} | {plan.pct(en)} | {plan.pct(zh)} | {diff} |')
    return out + ['', prose.CHEN_2012_CHINESE]


def speaker_section(results):
    """Section 1c: the beam reranked by the speakers, beside the beam alone (empty without them)."""
    rows = [(p, lang) for lang in ('en', plan.MANDARIN) for p in reranked(results, lang)]
    if not rows:
        return []
    out = section('### 1c. Pragmatic reranking with a speaker', prose.SPEAKER, 'protocol', 'language',
                  'task', 'beam 10 alone', '+ speaker', 'chosen W per test map')
    for protocol, lang in rows:
        for task, start in plan.SPEAKER_RUNS:
            alone = find(results, protocol, task, 'beam', None, start, lang)
            spoken = find(results, protocol, task, 'beam', None, start, lang, spoken=True)
            chosen = ', '.join(f'{m} {c["weight"]} ({c["norm"]})'
                               for m, c in spoken['speaker']['maps'].items())
            out.append(f'| {protocol} | {corpus.language(lang).name} | {task} | '
                       f'{plan.pct(alone["accuracy"])} ± {plan.pct(alone["stderr"])} | '
                       f'{plan.pct(spoken["accuracy"])} ± {plan.pct(spoken["stderr"])} | {chosen} |')
    return out


def update_readme(path, results):
    """Replace the text between README's results markers by Table 1, and the headline's by the headline.

    A pair of markers missing from the file is skipped; return whether any block was replaced.
    """
    text, done = Path(path).read_text(), False
    for start, end, lines in ((README_START, README_END, table1(results)),
                              (HEADLINE_START, HEADLINE_END, headline(results))):
        if start in text and end in text:
            head, rest = text.split(start, 1)
            text = head + start + '\n'.join(['', *lines, '']) + '\n' + end + rest.split(end, 1)[1]
            done = True
    Path(path).write_text(text)
    return done


def with_error(accuracy, n):
    """'a ± e': an accuracy with its binomial standard error over ``n`` examples, in %."""
    return f'{plan.pct(accuracy)} ± {plan.pct((accuracy * (1 - accuracy) / n) ** 0.5)}'


def headline(results):
    """The headline table: the mean over the four start headings, beside the paper's convention."""
    runs = {(r['where'], r['task']): r for r in results.get('headline', [])}
    if not runs:
        return []
    out = ['| where | follower | decoding | single, mean of the four start headings | '
           'strict multi, mean of the four start headings |', '|---|---|---|---|---|']
    for where in dict.fromkeys(w for w, *_ in plan.HEADLINE):
        single, multi = (runs.get((where, t)) for t in plan.TASKS)
        one = single or multi
        if one is None:
            continue
        decoding = 'beam 10' + (', reoriented' if one['reorient'] != 'off' else '') + \
            (' + speaker' if 'speaker' in one else '')
        cells = [with_error(r['mean_over_headings']['accuracy'], r['n']) if r else '–'
                 for r in (single, multi)]
        out.append(f'| {where} | models/{one["follower"]} | {decoding} | ' + ' | '.join(cells) + ' |')
    if 'vdev' in measured(results):
        s, m = (find(results, 'vdev', t, 'beam', None) for t in plan.TASKS)
        out.append(f'| held-out map, the paper\'s convention (the corpus hands over the start heading) | '
                   f'models/vdev | beam 10 | {with_error(s["accuracy"], s["n"])} | '
                   f'{with_error(m["accuracy"], m["n"])} |')
    return out + ['', prose.HEADLINE, '', 'Commands: ' + '; '.join(f'`{r["command"]}`' for r in runs.values())
                  + '.']


def render(results, models='models'):
    """Markdown for docs/RESULTS.md."""
    intro = prose.INTRO.format(models=models, date=results['date'], torch=results['torch'])
    out = ['# Results', '', intro, '']
    if results['limit']:
        out += [prose.SMOKE_RUN.format(limit=results['limit']), '']
    if top := headline(results):
        out += ['## From any start heading: what a robot meets', ''] + top + ['']
    out += ['## 1. Table 1: overall accuracy (beam 10, whole ensembles; members per fold in section 7)',
            ''] + table1(results)
    gaps = [f'{p} ' + ', '.join(f'{t} {gap(results, p, t):+.2f}' for t in plan.TASKS)
            for p in measured(results)]
    out += ['', 'Gap to the paper (ours - paper, points): ' + '; '.join(gaps) + '.']
    out += mandarin(results)
    out += robustness_section(results)
    out += speaker_section(results)
    out += ['', '## 2. Greedy vs beam, one model vs the ensemble', '',
            '| protocol | models | decoding | single | multi | paper single | paper multi |',
            '|---|---|---|---|---|---|---|']
    for protocol in measured(results):
        for decode, members in plan.SETTINGS:
            s, m = (find(results, protocol, t, decode, members)['accuracy'] for t in plan.TASKS)
            paper = PAPER[(protocol, decode)] if members is None else ('', '')
            label = 'member-00 alone' if members == 1 else f'ensemble of {results_members(results, protocol)}'
            out.append(f'| {protocol} | {label} | {decode}{" 10" if decode == "beam" else ""} | '
                       f'{plan.pct(s)} | {plan.pct(m)} | {paper[0]} | {paper[1]} |')
    out += ['', 'Every member alone (greedy, single-sentence), mean ± sd over the members: ' + ', '.join(
        f'{p} {100 * mean(a):.2f} ± {100 * sd(a):.2f} (min {100 * min(a):.2f}, max {100 * max(a):.2f})'
        for p, a in results['member_accuracy'].items()) + '.', '']
    out += ['### Where a paragraph starts', '',
            prose.PARAGRAPH_START, '',
            '| protocol | decoding (ensemble) | multi, strict (the paragraph path\'s start) | '
            'multi from the first sentence\'s start | paper |', '|---|---|---|---|---|']
    for protocol in measured(results):
        for decode in ('greedy', 'beam'):
            a, b = (find(results, protocol, 'multi', decode, None, st)['accuracy']
                    for st in (plan.MAIN_START, plan.OTHER_START))
            out.append(f'| {protocol} | {decode}{" 10" if decode == "beam" else ""} | {plan.pct(a)} | '
                       f'{plan.pct(b)} | {PAPER[(protocol, decode)][1]} |')
    out += ['', '## 3. Table 3: fraction within d halls of the goal (vDev, beam 10, ensemble)', '',
            '| task | | d = 0 | d = 1 | d = 2 | d = 3 |', '|---|---|---|---|---|---|']
    for task in plan.TASKS:
        if 'vdev' in measured(results):
            within = find(results, 'vdev', task, 'beam', None)['within']
            out.append(f'| {task} | ours | ' + ' | '.join(plan.pct(within[str(d)]) for d in range(4)) + ' |')
        out.append(f'| {task} | paper | ' + ' | '.join(f'{v:.2f}' for v in PAPER_WITHIN[task]) + ' |')
    out += ['', prose.WITHIN, '',
            '## 4. Per test map (beam 10, ensemble)', '',
            '| protocol | task | ' + ' | '.join(MAPS) + ' | all |', '|---|---|' + '---|' * (len(MAPS) + 1)]
    for protocol in measured(results):
        for task in plan.TASKS:
            r = find(results, protocol, task, 'beam', None)
            out.append(f'| {protocol} | {task} | ' + ' | '.join(
                f'{plan.pct(r["per_map"][m]["accuracy"])} (n={r["per_map"][m]["n"]})' for m in MAPS
                if m in r['per_map']) + f' | {plan.pct(r["accuracy"])} (n={r["n"]}) |')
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
    options = '; '.join(f'models/{g}: `{json.dumps(o)}`' for g, o in groups.items())
    out += ['', prose.ALL_MODELS.format(mib=f'{total / 2 ** 20:.1f}', options=options), '',
            prose.PROTOCOLS, '', prose.TASKS, '',
            '## 8. Commands', '', '| measurement | command | seconds |', '|---|---|---|']
    for r in results['runs']:
        where = f' start={r["start"]}' if r.get('start') not in (None, plan.MAIN_START) else ''
        where += f' lang={r["lang"]}' if r.get('lang', 'en') != 'en' else ''
        out.append(f'| {r["protocol"]} {r["task"]} {r["decode"]} members={r["members"] or "all"}{where}: '
                   f'{plan.pct(r["accuracy"])} | `{r["command"]}` | {r["seconds"]:.0f} |')
    return '\n'.join(out) + '\n'


def robustness_section(results):
    """Section 1b: accuracy from each start heading, strict multi, and the planner's segmentation."""
    runs = {(r['task'], r['decode'], r['heading'], r.get('segmentation'), 'speaker' in r): r
            for r in results.get('robustness', [])}
    if not runs:
        return []
    out = section('### 1b. From any start heading (vDev, whole ensembles)', prose.START_HEADINGS,
                  'start heading', 'single, greedy', 'single, beam 10', 'unknown-start sentences, beam 10',
                  '... naming a landmark', '... naming nothing', 'strict multi, beam 10')

    def cell(r, n=False):
        if r is None:
            return '–'
        return f'{plan.pct(r["accuracy"])} ± {plan.pct(r["stderr"])}' + (f' (n={r["n"]})' if n else '')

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
    out.append('| **mean of the four** | ' + ' | '.join(map(plan.pct, means)) + ' |')
    beam, multi_spoken = (runs.get((t, 'beam', 'all', seg, True)) for t, seg in (('single', None),
                                                                                ('multi', 'gold')))
    if beam and multi_spoken:
        b, m = beam['mean_over_headings'], multi_spoken['mean_over_headings']
        means = [b.get('accuracy'), *(b.get(k) for k in groups), m.get('accuracy')]
        out.append('| **mean of the four, + speaker reranking** | | '
                   + ' | '.join(map(plan.pct, means)) + ' |')
    planner = runs.get(('multi', 'beam', 'convention', 'planner', False))
    if planner and multi:
        gold = multi['headings']['convention']
        change = 100 * (planner['accuracy'] - gold['accuracy'])
        out += ['', prose.AS_SENT.format(planner=cell(planner), n=planner['n'], gold=cell(gold),
                                         change=f'{change:+.2f}')]
    done = '; '.join(f'`{r["command"]}`' for r in runs.values())
    return out + ['', f'Commands: {done}.']


def table2(results, models):
    """Section 5, Table 2: the full model and each ablation, or which folds are not trained yet."""
    out = ['## 5. Table 2: model-component ablations (vDev, beam 10, whole ensembles)', '',
           '| model | members per fold | single | members alone (greedy single), mean ± sd | '
           'multi, strict (the paragraph path\'s start) | multi from the first sentence\'s start | '
           'against the full model of its size: single / strict multi; members alone (in their pooled sd) | '
           'paper single | paper multi |', '|---|---|---|---|---|---|---|---|---|']
    entries, untrained, full_of_size = results.get('ablations', {}), [], {}
    full_alone = results['member_accuracy'].get('vdev') or []
    for a in ablations.ABLATIONS:
        if a.key == ablations.FULL:
            entry = {'runs': [r for r in results['runs'] if r['protocol'] == 'vdev'
                              and r.get('lang', 'en') == 'en' and r['members'] is None],
                     'member_accuracy': full_alone, 'members': results_members(results, 'vdev')}
            cut = sorted({r['members'] for r in entries.get(a.key, {}).get('runs', [])})
            rows = [(a.label, entry)] + [
                (f'{a.label}, its first {n} members', {
                    'runs': [r for r in entries[a.key]['runs'] if r['members'] == n],
                    'member_accuracy': full_alone[:n], 'members': n}) for n in cut]
        else:
            entry = entries.get(a.key, {})
            folds = entry.get('folds', {})
            entry['members'] = '/'.join(str(folds[m]['members']) for m in MAPS if m in folds) or '–'
            rows = [(a.label, entry)]
        for label, entry in rows:
            runs = {(r['task'], r.get('start') or plan.MAIN_START): r['accuracy']
                    for r in entry.get('runs', []) if r['decode'] == 'beam' and 'speaker' not in r}
            if not runs:
                missing = [m for m, st in entry.get('status', {}).items() if st != 'checkpoints']
                untrained.append((a, missing))
                out.append(f'| {label} | {entry["members"]} | not trained yet | | | | | '
                           f'{a.paper[0]:.2f} | {a.paper[1]:.2f} |')
                continue
            alone = entry.get('member_accuracy') or []
            spread = f'{100 * mean(alone):.2f} ± {100 * sd(alone):.2f}' if alone else '–'
            cells = [plan.pct(runs.get(k)) for k in (('single', plan.MAIN_START), ('multi', plan.MAIN_START),
                                                     ('multi', plan.OTHER_START))]
            if a.key == ablations.FULL:
                full_of_size[entry['members']], versus = (runs, alone), '–'
            else:
                sizes = {f['members'] for f in entry.get('folds', {}).values()}
                full = full_of_size.get(sizes.pop()) if len(sizes) == 1 else None
                versus = against((runs, alone), full) if full else '–'
            out.append(f'| {label} | {entry["members"]} | {cells[0]} | {spread} | {cells[1]} | {cells[2]} | '
                       f'{versus} | {a.paper[0]:.2f} | {a.paper[1]:.2f} |')
    out += ['', prose.ABLATIONS]
    differs = [(a, m, d) for a in ablations.ABLATIONS[1:]
               for m, f in entries.get(a.key, {}).get('folds', {}).items() if (d := f.get('differs'))]
    if differs:
        out += ['', '**Recipe differences from the full model** (besides the switch): ' + '; '.join(
            f'{a.key}/{m}: `{json.dumps(d)}`' for a, m, d in differs) + '.']
    records = {(a, m): r for a in ablations.ABLATIONS[1:] for m in MAPS
               if (r := ablations.fold_record(ablations.folder(models, a) / m)) is not None}
    if untrained:
        minutes = sorted(r['train_seconds'] / 60 for r in records.values() if 'train_seconds' in r)
        took = f' (on one core the trained folds took {minutes[0]:.0f} to {minutes[-1]:.0f} minutes each, ' \
            'their fold.json `train_seconds`)' if minutes else ''
        out += ['', prose.NOT_TRAINED.format(took=took), '', '```']
        out += [train_command(models, a, m) for a, missing in untrained for m in missing]
        out += ['```']
    if records:
        out += ['', prose.TRAINED, '', '```'] + [train_command(models, a, m) for a, m in records] + ['```']
    return out


def against(row, full):
    """A Table 2 row minus the full model of its size (each a (runs, members alone) pair), in points.

    The members' difference is also given in their pooled standard deviation (the seed spread).
    """
    (runs, alone), (full_runs, full_alone) = row, full
    keys = (('single', plan.MAIN_START), ('multi', plan.MAIN_START))
    single, multi = (f'{100 * (runs[k] - full_runs[k]):+.2f}' if k in runs and k in full_runs else '–'
                     for k in keys)
    if not (alone and full_alone):
        return f'{single} / {multi}'
    gap, pooled = mean(alone) - mean(full_alone), ((sd(alone) ** 2 + sd(full_alone) ** 2) / 2) ** 0.5
    spread = f' ({gap / pooled:+.1f} sd)' if pooled else ''
    return f'{single} / {multi}; {100 * gap:+.2f}{spread}'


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


def train_command(models, ablation, name, members=ablations.MEMBERS):
    """The ``law-nav train`` command for fold ``name`` of ``ablation``.

    Once trained, the options its fold.json records; else the full model's recipe with the
    ablation's switches and ``members``.
    """
    out = ablations.folder(models, ablation) / name
    record = ablations.fold_record(out)
    if record is not None:
        return 'law-nav train ' + ' '.join(ablations.flags(train.options(), record['options'], out))
    options = ablations.recipe(models, name) or {'protocol': 'vdev', 'held_out': name}
    options.update(dict(ablation.switches))
    options['members'] = members
    return 'law-nav train ' + ' '.join(ablations.flags(train.options(), options, out))
