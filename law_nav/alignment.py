"""Routes sentence by sentence, with the attention weights behind each decision (Figures 2 and 3).

A ``Segment`` is what the model did with one sentence: its words, its decisions (the moves, then
``stop`` if it stopped) and the poses it passed, plus the ensemble's mean attention over the words at
each decision (``Policy.trace``). The weights are recomputed along the route after decoding, so
decoding itself runs at full speed: the decoder restarts at every sentence and is deterministic, so
the trace sees exactly what the decoder saw at each step of the route it chose.

Beam search keeps no sentence boundaries in its hypotheses; ``route`` finds the seed each sentence's
hypothesis grew from by its score (seed score + the sentence's log-probabilities along the route),
so the boundaries are the ones the search actually took, not merely a reading with the same moves.
"""
import math
from dataclasses import dataclass

from law_nav import beam_search, greedy
from law_nav.corpus import language
from law_nav.policy import MAX_STEPS
from law_nav_sim.observation import observe
from law_nav_sim.world import ACTIONS

DECODERS = ('greedy', 'beam')


@dataclass
class Segment:
    """One sentence of a route: words, moves, poses (start first), whether it stopped, attention."""

    words: list
    moves: list
    poses: list
    stopped: bool
    attention: object = None       # tensor (len(decisions), len(words)) or None

    @property
    def decisions(self):
        """The actions decided, one per attention row: the moves, then ``stop`` if it stopped."""
        return self.moves + (['stop'] if self.stopped else [])


def attention(policy, words, moves, views, stopped):
    """The attention rows of one sentence from the views it decided on (the start's first).

    ``views`` holds at least one view per move, and the final one if the sentence stopped there.
    """
    _, weights = policy.trace(words, views[:len(moves) + bool(stopped)])
    return weights


def route(policy, world, start, sentences, decode='beam', beam=10, max_steps=MAX_STEPS):
    """Follow ``sentences`` (token lists, or texts in the policy's language) from ``start``.

    Return one Segment per sentence.

    ``decode`` is ``greedy`` or ``beam`` (the same route as ``greedy.follow`` / ``beam_search.follow``).
    """
    if decode not in DECODERS:
        raise ValueError(f'unknown decoder {decode!r}; use one of {DECODERS}')
    tokenize = language(policy.lang).tokenize
    sentences = [tokenize(s) if isinstance(s, str) else list(s) for s in sentences]
    if decode == 'beam':
        return _beam_route(policy, world, start, sentences, beam, max_steps)
    segments, pose = [], start
    for tokens in sentences:
        moves, poses, stopped = greedy.follow_sentence(policy, world, pose, tokens, max_steps)
        segments.append(Segment(tokens, moves, poses, stopped))
        pose = poses[-1]
    for s in segments:
        s.attention = attention(policy, s.words, s.moves, [observe(world, p) for p in s.poses], s.stopped)
    return segments


def _beam_route(policy, world, start, sentences, beam, max_steps):
    """The best beam hypothesis, cut where the search ended each sentence (see the module doc)."""
    beams = [[beam_search.Hypothesis(0.0, [], [start])]]
    for tokens in sentences:
        beams.append(beam_search.search_sentence(policy, world, beams[-1], tokens, beam, max_steps))
    h, segments = beams[-1][0], []
    for tokens, seeds in zip(reversed(sentences), reversed(beams[:-1])):
        best = None
        for seed in seeds:
            n = len(seed.actions)
            if h.actions[:n] != seed.actions or h.poses[:n + 1] != seed.poses:
                continue
            segment = Segment(tokens, h.actions[n:], h.poses[n:], len(h.actions) - n < max_steps)
            probs, segment.attention = policy.trace(
                tokens, [observe(world, p) for p in segment.poses[:len(segment.decisions)]])
            logp = sum(math.log(max(float(probs[t, ACTIONS.index(a)]), 1e-30))
                       for t, a in enumerate(segment.decisions))
            miss = abs(seed.score + logp - h.score)
            if best is None or miss < best[0]:
                best = (miss, seed, segment)
        segments.append(best[2])
        h = best[1]
    return segments[::-1]


def poses_of(segments):
    """The whole route's poses, start first."""
    return segments[0].poses[:1] + [p for s in segments for p in s.poses[1:]]
