"""Routes sentence by sentence, with the attention weights behind each decision (Figures 2 and 3).

A ``Segment`` is what the model did with one sentence: its words, its decisions (the moves, then
``stop`` if it stopped) and the poses it passed, plus the ensemble's mean attention over the words at
each decision (``Policy.trace``). The weights are recomputed along the route after decoding, so
decoding itself runs at full speed: the decoder restarts at every sentence and is deterministic, so
the trace sees exactly what the decoder saw at each step of the route it chose.

Beam search hypotheses record where each sentence ended (``beam_search.Hypothesis.ends``), so the
boundaries are the ones the search actually took, not merely a reading with the same moves.
"""
from dataclasses import dataclass

from law_nav import beam_search, greedy
from law_nav.corpus import language
from law_nav.policy import MAX_STEPS
from law_nav_sim.observation import observe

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
    """The best beam hypothesis, cut where the search ended each sentence (``Hypothesis.segments``)."""
    out = []
    [[best, *_]] = beam_search.finals(policy, [(world, start, sentences)], beam, max_steps)
    for tokens, (moves, poses) in zip(sentences, best.segments()):
        segment = Segment(tokens, moves, poses, len(moves) < max_steps)
        views = [observe(world, p) for p in poses[:len(segment.decisions)]]
        _, segment.attention = policy.trace(tokens, views)
        out.append(segment)
    return out


def poses_of(segments):
    """The whole route's poses, start first."""
    return segments[0].poses[:1] + [p for s in segments for p in s.poses[1:]]
