"""``law-nav evaluate``: decode held-out instructions with trained ensembles and score them.

``--models DIR`` holds one folder per held-out map (``DIR/grid``, ``DIR/jelly``, ``DIR/l``); each
test map is decoded by the models that never saw it, and scores are size-weighted over the folds
(Mei et al. 2016). A DIR that itself holds ``member-*.pt`` files decodes every map.
  single  each sentence of SingleSentence.xml from its start pose; success = final x, y and heading
          equal the gold final pose.
  multi   each of the 706 paragraphs of Paragraph.xml, sentence by sentence, from the first pose of
          the paragraph's own path (--start paragraph, the strict protocol) or from its first
          sentence's start pose (--start sentence, the authors' convention); success = final x, y
          equal the final x, y of the paragraph's own gold path. --segmentation planner splits the
          paragraph's own text with the planner's splitter instead of the corpus's sentences;
          --segmentation joined decodes the corpus's sentences as one sequence.
--start-heading: every paragraph and 701 sentences start with an unknown heading; they start at
h - 90 for the first known heading h (the corpus convention) or at h, h + 90, h + 180 ('all': each).
--reorient (beam): search those (unknown) or all instructions from their pose turned to face each of
the four headings, the turns free, so that the search, not the convention, picks the way to start.
--split validation scores the validation set of each fold instead of its test map: single, the
fold's validation sentences minus copies of training sentences; multi, the paragraphs of the fold's
validation split (all on its training maps), strict start, gold sentences (``folds.validation``).
Recipe choices are made there, never on the test maps; ``per_map`` is then keyed by the fold.
``within``: the fraction whose final node is at most d halls from the gold final node (Table 3).
``--lang``: the instruction language (en, or zh: the Mandarin translation); by default the one the
models were trained on (stored in their files). Asking for another language is an error.
Scoring is ``law_nav.metrics`` (shared with ``law-nav score``).
"""
import json
import time
from dataclasses import replace

from law_nav import corpus, decoding, folds, greedy, metrics, progress, rerank, speaker
from law_nav.batch import Data, Table
from law_nav.checkpoint import load_policy
from law_nav.corpus import MAPS
from law_nav.folds import examples_of, fold_folder, reorient_flags
from law_nav.model_files import ModelError

SPLITS = ('test', 'validation')   # what a fold is scored on: its test map, or its validation split


def language_of(policy, folder, lang=None):
    """The language to evaluate ``policy`` (loaded from ``folder``) in: ``lang`` if it is the model's."""
    if lang is not None and lang != policy.lang:
        raise ModelError(f'{folder} was trained on {corpus.language(policy.lang).name} instructions '
                         f'(lang {policy.lang}), not lang {lang}: use --lang {policy.lang} or leave it out')
    return policy.lang


def decode_all(policy, examples, decode='greedy', beam=10, done=None, reorient=None):
    """Decode (world, start pose, sentences) examples, all at once; return (actions, poses) each.

    ``done(n)`` is called as each group of n sentences is decoded (a progress bar). ``reorient``:
    one flag per example, beam search only (``decoding.routes``, as the planner decodes).
    """
    if decode == 'beam':
        return [(h.actions, h.poses) for h in decoding.routes(policy, examples, beam, reorient, done=done)]
    if any(reorient or ()):
        raise ModelError('reorientation (--reorient) needs --decode beam')
    return greedy.decode(policy, examples, done=done)


def sweep(all_scored, goals, task='single', weights=rerank.WEIGHTS, norms=rerank.NORMS):
    """Accuracy (``metrics.success`` of ``task``) at every (norm, weight): {norm: {weight: accuracy}}.

    Also return the best (weight, norm): the highest accuracy, the smallest weight (then 'sum') of equals.
    """
    table = {n: {w: sum(metrics.success(task, g, poses[-1])
                        for (_, poses), g in zip(rerank.chosen(all_scored, w, n), goals)) / len(goals)
                 for w in weights} for n in norms}
    best = max(((table[n][w], -w, -i) for i, n in enumerate(norms) for w in weights))
    return table, (-best[1], norms[-best[2]])


def validation_sweep(policy, spoken, task='single', beam=10, done=None, reorient='off'):
    """``rerank.sweep`` on the validation instructions of the follower's fold: (table, (weight, norm), n).

    ``reorient`` as the test run's (``folds.reorient_flags``).
    """
    valid = folds.validation(policy.meta, task)
    todo = [(corpus.world(e.map), e.start, words) for e, words in valid]
    scored = decoding.scored_beams(policy, spoken, todo, beam, done, reorient_flags(valid, reorient))
    return (*sweep(scored, [e.goal for e, _ in valid], task), len(valid))


def speaker_choice(policy, folder, task, beam, weight, norm='sum', reorient='off', save=None):
    """The ``decoding.Rerank`` of the speaker in ``folder`` for ``policy``, and how its weight was chosen.

    ``weight``: a number (with ``norm``) for every instruction; 'auto', the (weight, norm) of each
    kind stored with the speaker (``rerank.stored_weights``); 'sweep', the best on the validation
    instructions of ``task`` of the follower's fold (``validation_sweep``, with ``reorient``), for
    every instruction; with ``save`` (the follower's folder) it is stored with the speaker as the
    choice for that task's kind, naming the follower.
    """
    if weight != 'sweep':
        reranker = decoding.load_reranker(folder, weight, policy.meta, norm)
        stored = {kind: {'weight': w, 'norm': n} for kind, (w, n) in reranker.weights.items()}
        return reranker, ({'stored': stored} if weight == 'auto' else {'weight': weight, 'norm': norm})
    reranker = decoding.load_reranker(folder, 0.0, policy.meta)
    table, (weight, norm), n = validation_sweep(policy, (reranker.model, reranker.vocab), task, beam,
                                                reorient=reorient)
    choice = {'weight': weight, 'norm': norm, 'validation': table, 'validation_n': n}
    if save:
        rerank.store_weight(folder, rerank.TASK_KINDS[task], {**choice, 'follower': str(save),
                                                              'reorient': reorient, 'beam': beam})
    return replace(reranker, weights={kind: (weight, norm) for kind in rerank.KINDS}), choice


def reranked(policy, reranker, task, examples, goals, beam, done, flags=None):
    """Beam-decode instructions and choose by follower and speaker (``decoding.routes``).

    Return (decoded, the beam's own accuracy on ``goals``, weight 0). ``flags``: the test run's
    reorientation flag per example.
    """
    scored = decoding.scored_beams(policy, (reranker.model, reranker.vocab), examples, beam, done, flags)
    beam_only = sweep(scored, goals, task, (0.0,), ('sum',))[0]['sum'][0.0]
    return [(h.actions, h.poses) for h in decoding.chosen(scored, examples, reranker)], beam_only


def check_split(split, start='paragraph', heading='convention', segmentation='gold', speakers=None):
    """ValueError unless ``split`` is one of ``SPLITS`` and its options fit.

    'validation' scores the strict start and the corpus's sentences (gold or joined), from any start
    heading, without speakers.
    """
    if split not in SPLITS:
        raise ValueError(f'unknown split {split!r}; use one of {SPLITS}')
    if split == 'validation' and (start != 'paragraph' or segmentation == 'planner' or speakers is not None):
        raise ValueError('--split validation scores --start paragraph and --segmentation gold or joined '
                         'only, without --speaker')


def evaluate(models, task, decode='greedy', beam=10, maps=MAPS, limit=None, members=None,
             predictions=None, start='paragraph', heading='convention', segmentation='gold',
             lang=None, speakers=None, speaker_weight=0.0, speaker_norm='sum', split='test', reorient='off',
             save_weight=False):
    """Decode and score; write one JSON line per example to the file object ``predictions``.

    ``split='validation'``: each fold's validation instructions (``folds.validation``) instead of
    its test map ``name`` (strict start, gold sentences, no speaker; ``heading`` as for the test map).

    ``speakers``: rerank the beam's final candidates with the speakers in that folder (beam
    decoding) at ``speaker_weight`` (``speaker_choice``: a number, 'auto' or 'sweep'; with
    ``save_weight`` a sweep's choice is stored with each speaker).

    ``reorient`` (beam): search these examples from all four headings (``folds.reorient_flags``).

    ``heading='all'`` runs the four start headings and returns their summaries under 'headings'
    with their mean; the other keys then describe the convention run. With ``reorient`` on, every
    instruction whose start heading is unknown is searched from the same four seeds whatever its
    start heading (``beam_search.start_beam``), so one run gives all four. ``lang`` None evaluates in the
    language the models were trained on (the first fold's; the other folds must share it).
    """
    check_split(split, start, heading, segmentation, speakers)
    if heading == 'all':
        if reorient != 'off':    # every unknown start is searched from all four: each heading's run is one
            one = evaluate(models, task, decode, beam, maps, limit, members, predictions, start, 'convention',
                           segmentation, lang, speakers, speaker_weight, speaker_norm, split, reorient,
                           save_weight)
            runs = {h: {**one, 'heading': h} for h in corpus.START_HEADINGS}
        else:
            runs = {h: evaluate(models, task, decode, beam, maps, limit, members, predictions, start, h,
                                segmentation, lang, speakers, speaker_weight, speaker_norm, split, reorient,
                                save_weight and h == 'convention')
                    for h in corpus.START_HEADINGS}
        keys = ('accuracy', 'unknown_start', 'unknown_start_landmark', 'unknown_start_no_landmark')
        mean = {k: sum(r[k] if k == 'accuracy' else r[k]['accuracy'] for r in runs.values()) / len(runs)
                for k in keys}
        return {**runs['convention'], 'heading': 'all', 'headings': runs, 'mean_over_headings': mean}
    if speakers is not None and decode != 'beam':
        raise ModelError('speaker reranking needs --decode beam')
    results, chosen, t0 = [], {}, time.time()
    for name in maps:
        folder = fold_folder(models, name)
        policy = load_policy(folder, members)
        lang = language_of(policy, folder, lang)
        if split == 'validation':
            examples = [(replace(e, start=corpus.with_start_heading(e, heading).start) if task == 'multi'
                         else corpus.with_start_heading(e, heading), words)
                        for e, words in folds.validation(policy.meta, task)[:limit]]
            if task == 'multi' and segmentation == 'joined':
                examples = folds.as_one_sentence(examples)
        else:
            examples = examples_of(task, name, start, heading, segmentation, policy.lang)[:limit]
        sentences = sum(len(s) for _, s in examples)
        with progress.bar(desc=f'{name} {task} {decode}', total=sentences, unit='sentence') as shown:
            todo = [(corpus.world(e.map), e.start, s) for e, s in examples]
            flags = reorient_flags(examples, reorient)
            if speakers is None:
                followed = decode_all(policy, todo, decode, beam, shown.update, flags)
            else:
                reranker, chosen[name] = speaker_choice(
                    policy, fold_folder(speakers, name, speaker.FILES), task, beam, speaker_weight,
                    speaker_norm, reorient, folder if save_weight else None)
                followed, chosen[name]['beam_accuracy'] = reranked(
                    policy, reranker, task, todo, [e.goal for e, _ in examples], beam, shown.update, flags)
        for (e, sentences), (actions, poses) in zip(examples, followed):
            scored = metrics.result(task, e.id, e.map, e.goal, poses[-1], e, sentences[0], lang)
            results.append({**scored, 'map': name})          # the fold (its test map)
            if predictions is not None:
                predictions.write(json.dumps({'id': e.id, 'map': e.map, 'task': task, 'actions': actions,
                                              'final_pose': list(poses[-1]),
                                              **({'fold': name} if split == 'validation' else {})}) + '\n')
    seconds = time.time() - t0
    return {**metrics.summarize(results), 'task': task, 'decode': decode,
            'beam': beam if decode == 'beam' else 1, 'members': members, 'models': str(models),
            'start': start if task == 'multi' else None, 'heading': heading, 'lang': lang,
            'segmentation': segmentation if task == 'multi' else None, 'split': split, 'reorient': reorient,
            'seconds': seconds,
            **({'speaker': {'speakers': str(speakers), 'maps': chosen}} if speakers is not None else {})}


def member_accuracies(models, maps=MAPS, limit=None):
    """Greedy single-sentence accuracy of every member alone, size-weighted over the folds (M,)."""
    table, correct, n = Table(), 0, 0
    for name in maps:
        policy = load_policy(fold_folder(models, name))
        data = Data([e for e, _ in examples_of('single', name, lang=policy.lang)[:limit]],
                          policy.vocab, table)
        rows = greedy.greedy_rows(policy.model, table, data)
        correct, n = correct + (rows == data.goal).sum(1), n + len(data)
    return (correct / n).tolist()
