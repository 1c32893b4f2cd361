"""``law-nav bench``: training time per fold and decoding throughput, measured in one run.

train     training throughput in member-sentences per second and reference steps per
          member-sentence: today's step (fold l alone) against this one, one fold alone and the three
          vDev folds as one batched model, on one thread and on two; from them an estimate of the
          shipped recipe's core-time (three folds x 10 members x 20 epochs), not a measured training.
decode    sentences per second, greedy and beam (batched: ``greedy.decode``, ``beam_search.decode``),
          for member-00 alone and for the ensemble; the planner's step-by-step greedy decoder on the
          same sentences; and that decoder with the members in a Python loop instead of one batch.
evaluate  ``law-nav evaluate`` of all 3,237 sentences, greedy and beam 10, as a multiple of 10,000
          steps of the CPU reference (``law_nav.timing``) measured just before and after each.
scaling   decode time against sentences (100, 1,000, 3,237) and ensemble size (1, 5, 10, 20),
          planner step against ensemble size, each also as a multiple of the reference step
          measured just before and after it (with the load average).
"""
import json
import statistics
import time
from pathlib import Path

import torch

from law_nav import corpus, evaluate, folds, greedy, timing, train
from law_nav.checkpoint import load_member, load_policy
from law_nav.model import LAW
from law_nav.policy import Policy
from law_nav.train import Fold, Group
from law_nav_sim.observation import observe


class LoopPolicy(Policy):
    """The same ensemble rule computed member by member in a Python loop (the slow reference)."""

    def __init__(self, policy):
        """Split ``policy``'s M-member model into M single-member policies."""
        m = policy.model
        self.parts = [Policy(LAW.stack(m.config, [m.member_state(i)]), policy.vocab)
                      for i in range(m.members)]
        super().__init__(m, policy.vocab)

    def encode(self, tokens):
        """Encode once per member."""
        return [p.encode(tokens) for p in self.parts]

    def start(self, sentences, batch=1):
        """One start state per member."""
        return [p.start(s, batch) for p, s in zip(self.parts, sentences)]

    def step(self, sentences, states, observations):
        """Step every member and average the probabilities."""
        out = [p.step(s, st, observations) for p, s, st in zip(self.parts, sentences, states)]
        return torch.stack([probs for probs, _ in out]).mean(0), [st for _, st in out]


def recipe_group(maps, members, seed=0, **switches):
    """The vDev folds ``maps`` of the shipped recipe (``law-nav train``'s defaults) as one ``Group``.

    Every run is at the start of its first epoch; ``switches`` go to ``Group`` (fused, stepwise).
    """
    args = train.options().parse_args(['--out', '-', '--seed', str(seed)])
    runs = [Fold(*folds.fold_sets('vdev', name, seed, mirror=args.mirror), seed, members, name=name)
            for name in maps]
    group = Group(runs, train.model_config(args), args.lr, args.weight_decay, **switches)
    for r in group.runs:
        r.next_epoch(args.batch)
    return group, args


def steps_of(group, args, steps):
    """Run ``steps`` training steps of ``group``."""
    for _ in range(steps):
        group.step(args.batch, args.unk_rate, args.loss_per)


def training_rate(maps, members, steps, threads=1, warm=3, **switches):
    """Training steps of the folds ``maps`` as one batched model, on ``threads`` torch threads.

    Member-sentences per second (members x batch x steps / seconds) and reference steps per
    member-sentence, the reference (one thread) measured just before and after the timed steps.
    """
    group, args = recipe_group(maps, members, **switches)
    steps_of(group, args, warm)

    def timed():
        torch.set_num_threads(threads)
        try:
            steps_of(group, args, steps)
        finally:
            torch.set_num_threads(1)
    _, seconds, ref = timing.against_reference(timed)
    sentences = steps * group.model.members * args.batch
    return {'folds': list(maps), 'members': group.model.members, 'threads': threads, 'steps': steps,
            'seconds': seconds, 'member_sentences_per_second': sentences / seconds,
            'reference_steps_per_member_sentence': seconds / sentences / (ref['reference_step_ms'] / 1e3),
            'steps_per_epoch': [len(r.batches) for r in group.runs], **ref}


def validation_cost(maps, members):
    """Reference steps of one epoch's greedy validation of each fold's ``members`` (one thread)."""
    group, _ = recipe_group(maps, members)
    out = {}
    for r in group.runs:
        _, seconds, ref = timing.against_reference(r.validate, group.members_of(r), 1)
        out[r.fold.name] = seconds / (ref['reference_step_ms'] / 1e3)
    return out


def recipe_estimate(rates, validation, members, epochs, batch=2):
    """Core-time of the shipped recipe (three vDev folds, ``epochs``), in reference steps, from rates.

    Today: each fold alone with the step of before (``today``). Now: the three folds as one batched
    model (``three_folds``) while all three train, then the rate of one fold alone (``one_fold``)
    for the longer folds' last steps (a lower rate than two folds', so the estimate errs high);
    with two threads the core-time is twice the wall time. Validation the same in both.
    """
    steps = sorted(rates['today']['steps_per_epoch'] + rates['today_other_folds'])
    work = [epochs * s * members * batch for s in steps]                  # member-sentences per fold
    valid = epochs * sum(validation.values())

    def cost(key):
        return rates[key]['reference_steps_per_member_sentence']
    today = sum(work) * cost('today') + valid
    out = {'today_reference_steps': today}
    for t in (1, 2):
        shared = 3 * work[0]                          # all three folds train until the shortest is done
        rest = sum(work) - shared
        now = t * (shared * cost(f'three_folds_threads_{t}') + rest * cost(f'one_fold_threads_{t}')) + valid
        out[f'now_threads_{t}_reference_steps'] = now
        out[f'now_threads_{t}_over_today'] = now / today
    return out


def bench_train(steps=20, members=10, epochs=20):
    """Training throughput, today's step against this one, one fold and the three-fold grid, 1 and 2 threads.

    ``today``: fold ``l`` alone with teacher forcing through the decoder's step (``LAW.stepped``)
    and the per-tensor Adam loop, as training ran before; then the training forward with the fused
    Adam, fold ``l`` alone and the three vDev folds as one batched model. Every rate on the same
    first batches of each fold, with the reference step measured around it.
    """
    rates = {'today': training_rate(('l',), members, steps, stepwise=True, fused=False)}
    for threads in (1, 2):
        rates[f'one_fold_threads_{threads}'] = training_rate(('l',), members, steps, threads)
        rates[f'three_folds_threads_{threads}'] = training_rate(corpus.MAPS, members, steps, threads)
    rates['today_other_folds'] = [n for n, name in zip(rates['three_folds_threads_1']['steps_per_epoch'],
                                                       corpus.MAPS) if name != 'l']
    validation = validation_cost(corpus.MAPS, members)
    return {'rates': {k: v for k, v in rates.items() if k != 'today_other_folds'},
            'validation_reference_steps': validation,
            'recipe_estimate': recipe_estimate(rates, validation, members, epochs)}


def profile_training(maps=corpus.MAPS, members=10, steps=10, rows=30):
    """The torch.profiler table (operators by self CPU time) of ``steps`` training steps of ``maps``."""
    group, args = recipe_group(maps, members)
    steps_of(group, args, 3)
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
        steps_of(group, args, steps)
    return prof.key_averages().table(sort_by='self_cpu_time_total', row_limit=rows)


def shipped_training(models):
    """Wall-clock training time and size of each shipped fold, from its member files' metadata."""
    out = {}
    for name in corpus.MAPS:
        files = sorted((Path(models) / name).glob('member-*.pt'))
        if files:
            meta = load_member(files[0])[3]
            out[name] = {'members': len(files), 'epochs': meta['options']['epochs'],
                         'minutes': meta['train_seconds'] / 60}
    return out


def decode_rate(policy, examples, decode):
    """Sentences per second for ``decode`` over ``examples``, all decoded at once."""
    t0 = time.time()
    evaluate.decode_all(policy, [(corpus.world(e.map), e.start, s) for e, s in examples], decode)
    return len(examples) / (time.time() - t0)


def step_by_step_rate(policy, examples):
    """Sentences per second for the planner's step-by-step greedy decoder, one example at a time."""
    t0 = time.time()
    for e, sentences in examples:
        greedy.follow(policy, corpus.world(e.map), e.start, sentences)
    return len(examples) / (time.time() - t0)


def bench_decode(models, n):
    """Throughput of greedy and beam, member-00 and the ensemble, and the loop ratio."""
    name = corpus.MAPS[0]
    examples = folds.examples_of('single', name)[:n]
    folder = folds.fold_folder(models, name)
    ensemble, one = load_policy(folder), load_policy(folder, members=1)
    out = {f'{decode}_{label}_sentences_per_second': decode_rate(p, examples, decode)
           for decode in ('greedy', 'beam') for label, p in (('one_model', one), ('ensemble', ensemble))}
    loop = step_by_step_rate(LoopPolicy(ensemble), examples)
    step_by_step = step_by_step_rate(ensemble, examples)
    out.update({'members': ensemble.model.members, 'sentences': len(examples), 'map': name,
                'step_by_step_greedy_sentences_per_second': step_by_step,
                'batched_over_step_by_step_greedy':
                    out['greedy_ensemble_sentences_per_second'] / step_by_step,
                'loop_greedy_sentences_per_second': loop,
                'member_batching_over_loop_speedup': step_by_step / loop})
    return out


def bench_evaluate(models):
    """``law-nav evaluate`` of every single sentence (greedy and beam 10, whole ensembles).

    Seconds of each, and the same as a multiple of 10,000 reference steps measured around it:
    the issue's targets are greedy within 8x and beam 10 within 16x.
    """
    out = {'sentences': len(corpus.load_single())}
    for d in ('greedy', 'beam'):
        result, _, ref = timing.against_reference(evaluate.evaluate, models, 'single', d)
        ten_thousand = timing.REFERENCE_STEPS * ref['reference_step_ms'] / 1e3
        out[d] = {'seconds': result['seconds'],
                  'over_reference_10000_steps': result['seconds'] / ten_thousand, **ref}
    return out


def ensemble_of(folder, members):
    """The first ``members`` members of ``folder``, its members repeated if it has fewer (timing only)."""
    policy = load_policy(folder)
    model = policy.model
    states = [model.member_state(m % model.members) for m in range(members)]
    return Policy(LAW.stack(model.config, states), policy.vocab, policy.lang)


def step_seconds(policy, examples, steps=5):
    """Median seconds of the planner's model step (``SentenceFollower.decide``) on corpus views."""
    times = []
    for e, sentences in examples:
        view = observe(corpus.world(e.map), e.start)
        follower = greedy.SentenceFollower(policy, sentences[0])
        for _ in range(steps):
            t0 = time.perf_counter()
            follower.decide(view)
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_scaling(models, sizes=(100, 1000, 3237), members=(1, 5, 10, 20), n=300):
    """Cost against work, each figure also as a multiple of the reference step measured around it.

    Decoding time against the number of sentences (whole ensemble) and against the ensemble size
    (``n`` sentences), and the planner's model step against the ensemble size. Sentences of all
    three maps, decoded by the first fold's models; ``over_reference_10000_steps`` is the unit of
    the issue's throughput targets (all 3,237 sentences: greedy within 8x, beam 10 within 16x).
    """
    folder = folds.fold_folder(models, corpus.MAPS[0])
    pool = [(e, s) for name in corpus.MAPS for e, s in folds.examples_of('single', name)]
    out = {'by_sentences': [], 'by_members': []}

    def timed(row, key, run, *args):
        _, seconds, ref = timing.against_reference(run, *args)
        row[key] = {'seconds': seconds, 'over_reference_step': seconds / (ref['reference_step_ms'] / 1e3),
                    'over_reference_10000_steps':
                        seconds / (timing.REFERENCE_STEPS * ref['reference_step_ms'] / 1e3), **ref}

    policy = load_policy(folder)
    for size in sizes:
        row = {'sentences': len(pool[:size])}
        for d in ('greedy', 'beam'):
            timed(row, d, decode_rate, policy, pool[:size], d)
        out['by_sentences'].append(row)
    for m in members:
        p = ensemble_of(folder, m)
        row = {'members': m, 'sentences': len(pool[:n])}
        for d in ('greedy', 'beam'):
            timed(row, d, decode_rate, p, pool[:n], d)
        step, _, ref = timing.against_reference(step_seconds, p, pool[:60])
        row['planner_step'] = {'median_ms': 1e3 * step,
                               'median_over_reference_step': 1e3 * step / ref['reference_step_ms'], **ref}
        out['by_members'].append(row)
    return out


def store(path, result):
    """Write ``result``'s keys into the JSON file ``path``, keeping the keys it does not measure."""
    path = Path(path)
    stored = json.loads(path.read_text()) if path.exists() else {}
    path.write_text(json.dumps({**stored, **result}, indent=1) + '\n')
