"""Pragmatic reranking (Fried, Andreas & Klein, NAACL 2018): the follower proposes, a speaker chooses.

The follower's beam (``beam_search.finals``) keeps K final routes per sentence with their
log-probabilities f; the speaker (``law_nav.speaker``) gives s = log P(words | route) of each. The
chosen route maximises (1 - w) f + w s, with s divided by the number of words (and the end token)
for ``norm='word'``. At w = 0 the choice is the beam's own. ``sweep`` scores every (w, norm) on the
validation sentences of the follower's own fold (``validation``), never on its test map.
"""
from typing import NamedTuple

from law_nav import beam_search, corpus, metrics, speaker
from law_nav.checkpoint import ModelError
from law_nav.greedy import worlds_table

WEIGHTS = tuple(round(0.1 * i, 1) for i in range(10))
NORMS = ('sum', 'word')


class Scored(NamedTuple):
    """One sentence's final beam with the follower's and the speaker's log-probabilities."""

    hypotheses: list        # beam_search.Hypothesis, best first by the follower
    follower: list          # f of each
    speaker: list           # s of each
    words: int              # the sentence's words and the end token


def score(policy, spoken, examples, beam=10, done=None):
    """The final beams of single-sentence ``examples`` (world, start pose, [tokens]), scored.

    ``spoken`` is (speaker, vocabulary) from ``speaker.load``.
    """
    if any(len(sentences) != 1 for *_, sentences in examples):
        raise ValueError('speaker reranking scores single sentences (one sentence per example)')
    beams = beam_search.finals(policy, examples, beam, done=done)
    table = worlds_table(examples)
    routes, sentences = [], []
    for (world, _, [tokens]), hypotheses in zip(examples, beams):
        routes += [([table.index(world, p) for p in h.poses], h.actions + ['stop']) for h in hypotheses]
        sentences += [tokens] * len(hypotheses)
    logp = iter(speaker.route_logp(*spoken, table.features, routes, sentences))
    return [Scored(b, [h.score for h in b], [next(logp) for _ in b], len(spoken[1].ids(tokens)) + 1)
            for (*_, [tokens]), b in zip(examples, beams)]


def choose(scored, weight, norm='sum'):
    """The index of the hypothesis maximising (1 - w) f + w s (the first of equals)."""
    s = [v / scored.words for v in scored.speaker] if norm == 'word' else scored.speaker
    total = [(1 - weight) * f + weight * v for f, v in zip(scored.follower, s)]
    return max(range(len(total)), key=total.__getitem__)


def chosen(all_scored, weight, norm='sum'):
    """The (actions, poses) chosen for each sentence."""
    return [(s.hypotheses[i].actions, s.hypotheses[i].poses)
            for s in all_scored for i in [choose(s, weight, norm)]]


def sweep(all_scored, goals, weights=WEIGHTS, norms=NORMS):
    """Single-sentence accuracy at every (norm, weight): {norm: {weight: accuracy}}, and the best.

    The best is (weight, norm) of the highest accuracy, the smallest weight (then 'sum') of equals.
    """
    table = {n: {w: sum(metrics.success('single', g, poses[-1])
                        for (_, poses), g in zip(chosen(all_scored, w, n), goals)) / len(goals)
                 for w in weights} for n in norms}
    best = max(((table[n][w], -w, -i) for i, n in enumerate(norms) for w in weights))
    return table, (-best[1], norms[-best[2]])


def validation(meta):
    """The validation sentences of the fold a follower was trained on (its ``meta``), minus copies."""
    if meta.get('protocol') not in ('vdev', 'default'):
        raise ModelError(f'speaker weight auto needs a follower trained with a validation split '
                         f'(protocol vdev or default), not {meta.get("protocol")!r}')
    seed, lang = meta.get('options', {}).get('seed', 0), meta.get('lang', 'en')
    return speaker.fold_sets(meta['protocol'], meta.get('held_out'), seed, lang)[1]


def same_fold(follower_meta, speaker_meta):
    """ModelError unless the speaker was trained on the follower's fold (protocol, map, seed, language)."""
    def fold(meta):
        return (meta.get('protocol'), meta.get('held_out'), meta.get('options', {}).get('seed', 0),
                meta.get('lang', 'en'))
    if fold(follower_meta) != fold(speaker_meta):
        raise ModelError(f'the speaker was trained on fold {fold(speaker_meta)}, the follower on '
                         f'{fold(follower_meta)} (protocol, held-out map, seed, language)')


def validation_sweep(policy, spoken, beam=10, done=None):
    """``sweep`` on the validation sentences of the follower's fold: (table, (weight, norm), n)."""
    valid = validation(policy.meta)
    scored = score(policy, spoken, [(corpus.world(e.map), e.start, [e.tokens]) for e in valid], beam,
                   done)
    return (*sweep(scored, [e.goal for e in valid]), len(valid))
