"""Pragmatic reranking (Fried, Andreas & Klein, NAACL 2018): the follower proposes, a speaker chooses.

The follower's beam (``beam_search.finals``) keeps K final routes per instruction with their
log-probabilities f; the speaker (``law_nav.speaker``) gives s = log P(words | route) of each (for a
paragraph, the sum over its sentences, each on the part of the route the beam followed it on). The
chosen route maximises (1 - w) f + w s, with s divided by the number of words (and end tokens) for
``norm='word'``. At w = 0 the choice is the beam's own. ``evaluate.sweep`` scores every (w, norm) on
the validation sentences or paragraphs of the follower's own fold (``folds.validation``), never its
test map.
The beams are decoded and scored by ``decoding.scored_beams`` (this module holds the choice only).

The (weight, norm) chosen there is stored beside the speaker (``WEIGHT_FILE`` in its fold folder),
one for each kind of instruction (``kind_of``): a single sentence (chosen on the validation
sentences), or a paragraph of two or more (chosen on the validation paragraphs).
``--speaker-weight auto`` and the planner's ``speaker_weight: auto`` read it (``stored_weights``).
"""
import json
from pathlib import Path
from typing import NamedTuple

from law_nav.model_files import ModelError

WEIGHTS = tuple(round(0.1 * i, 1) for i in range(10))
NORMS = ('sum', 'word')
KINDS = ('sentence', 'paragraph')     # instructions of one sentence, and of more (kind_of)
TASK_KINDS = {'single': 'sentence', 'multi': 'paragraph'}   # what each task's validation sweep chooses
WEIGHT_FILE = 'weights.json'          # the chosen (weight, norm) of each kind, in a speaker's fold folder


def kind_of(sentences):
    """'sentence' for an instruction of one sentence, 'paragraph' for more."""
    return KINDS[sentences > 1]


def stored_weights(folder):
    """{kind: (weight, norm)} stored with the speaker in ``folder`` (ModelError if it has none)."""
    path = Path(folder) / WEIGHT_FILE
    try:
        found = json.loads(path.read_text())
        return {kind: (float(found[kind]['weight']), found[kind]['norm']) for kind in KINDS}
    except FileNotFoundError:
        raise ModelError(f'{folder} has no {WEIGHT_FILE}: choose the speaker weight on validation with '
                         f'law-nav evaluate --speaker-weight sweep --save-weight (single and multi), '
                         f'or give a number') from None
    except (ValueError, KeyError, TypeError) as e:
        raise ModelError(f'{path} is malformed ({type(e).__name__}: {e}): it needs '
                         f'{{"sentence"|"paragraph": {{"weight": W, "norm": "sum"|"word"}}}}') from None


def store_weight(folder, kind, choice):
    """Write ``choice`` ({weight, norm, ...}: how it was chosen) as ``kind``'s entry of ``WEIGHT_FILE``."""
    path = Path(folder) / WEIGHT_FILE
    found = json.loads(path.read_text()) if path.exists() else {}
    found[kind] = choice
    path.write_text(json.dumps(found, indent=1, sort_keys=True) + '\n')


class Scored(NamedTuple):
    """One instruction's final beam with the follower's and the speaker's log-probabilities."""

    hypotheses: list        # beam_search.Hypothesis, best first by the follower
    follower: list          # f of each
    speaker: list           # s of each: the sum over the instruction's sentences
    words: int              # the instruction's words and one end token per sentence


def choose(scored, weight, norm='sum'):
    """The index of the hypothesis maximising (1 - w) f + w s (the first of equals)."""
    s = [v / scored.words for v in scored.speaker] if norm == 'word' else scored.speaker
    total = [(1 - weight) * f + weight * v for f, v in zip(scored.follower, s)]
    return max(range(len(total)), key=total.__getitem__)


def chosen(all_scored, weight, norm='sum'):
    """The (actions, poses) chosen for each instruction."""
    return [(s.hypotheses[i].actions, s.hypotheses[i].poses)
            for s in all_scored for i in [choose(s, weight, norm)]]


def same_fold(follower_meta, speaker_meta):
    """ModelError unless the speaker was trained on the follower's fold (protocol, map, seed, language)."""
    def fold(meta):
        return (meta.get('protocol'), meta.get('held_out'), meta.get('options', {}).get('seed', 0),
                meta.get('lang', 'en'))
    if fold(follower_meta) != fold(speaker_meta):
        raise ModelError(f'the speaker was trained on fold {fold(speaker_meta)}, the follower on '
                         f'{fold(follower_meta)} (protocol, held-out map, seed, language)')
