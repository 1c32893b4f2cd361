"""The one way instructions become routes by beam search: ``law-nav evaluate`` and the planner alike.

``routes`` beam-searches instructions (``beam_search.finals``), each from its start pose or, with
its reorientation flag, from its pose turned to face each of the four headings (the turns free), and
takes each final beam's best hypothesis, or the one a speaker prefers (``Rerank``; Fried, Andreas &
Klein 2018). ``law-nav record`` gets the same routes through the planner node, which calls
``routes`` on one instruction at a time.

A ``Rerank`` holds the speaker and the weight of its log-probability: one (weight, norm) for
instructions of one sentence and one for longer ones (``rerank.kind_of``), as stored with the
speaker (``rerank.stored_weights``) or given as a number for both.
"""
from dataclasses import dataclass

from law_nav import beam_search, rerank, speaker
from law_nav.pose_table import worlds_table
from law_nav_sim.interface import DEFAULT_START
from law_nav_sim.world import Pose, load_world


@dataclass(frozen=True)
class Rerank:
    """A speaker (``speaker.load``'s model and vocabulary) and its (weight, norm) per kind of instruction."""

    model: object
    vocab: object
    weights: dict           # {'sentence': (weight, norm), 'paragraph': (weight, norm)}

    def weight_for(self, sentences):
        """The (weight, norm) for an instruction of ``sentences`` sentences."""
        return self.weights[rerank.kind_of(sentences)]


def load_reranker(folder, weight, follower_meta, norm='sum'):
    """The ``Rerank`` of the speaker in ``folder`` for a follower (its ``meta``; ModelError: other folds).

    ``weight`` and ``norm`` as for ``speaker_weights``.
    """
    return Rerank(*load_speaker(folder, follower_meta), speaker_weights(folder, weight, norm))


def load_speaker(folder, follower_meta):
    """(model, vocabulary) of the speaker in ``folder`` for a follower (its ``meta``; ModelError: others)."""
    model, vocab, meta = speaker.load(folder)
    rerank.same_fold(follower_meta, meta)
    return model, vocab


def speaker_weights(folder, weight, norm='sum'):
    """A ``Rerank``'s weights: {kind: (weight, norm)}.

    ``weight``: 'auto', the (weight, norm) of each kind stored with the speaker in ``folder``
    (``rerank.stored_weights``; ModelError if it has none), or a number in [0, 1], with ``norm``,
    for every instruction.
    """
    return rerank.stored_weights(folder) if weight == 'auto' else \
        {kind: (float(weight), norm) for kind in rerank.KINDS}


def scored_beams(policy, spoken, examples, beam=10, done=None, reorient=None, caps=None):
    """The final beams of ``examples`` (world, start pose, sentences), scored.

    ``spoken`` is (speaker, vocabulary) from ``speaker.load``. A paragraph's speaker score is the
    sum over its sentences of log P(sentence | the part of the route the beam followed it on); the
    free turns of a reoriented start are not part of any sentence. ``reorient`` and ``caps`` as for
    ``beam_search.finals``.
    """
    beams = beam_search.finals(policy, examples, beam, done=done, reorient=reorient, caps=caps)
    table = worlds_table(examples)
    routes, sentences = [], []
    for (world, _, words), hypotheses in zip(examples, beams):
        for h in hypotheses:
            routes += [([table.index(world, p) for p in poses], actions + ['stop'])
                       for actions, poses in h.segments()]
            sentences += words
    logp = iter(speaker.route_logp(*spoken, table.features, routes, sentences))
    return [rerank.Scored(b, [h.score for h in b], [sum(next(logp) for _ in words) for _ in b],
                          sum(len(spoken[1].ids(t)) + 1 for t in words))
            for (*_, words), b in zip(examples, beams)]


def routes(policy, examples, beam=10, reorient=None, reranker=None, done=None, caps=None):
    """The chosen hypothesis (``beam_search.Hypothesis``) of each (world, start pose, sentences) example.

    Without ``reranker`` it is the beam's best; with one, the hypothesis maximising
    (1 - w) follower + w speaker log-probability at the example's (w, norm) (``Rerank.weight_for``).
    ``reorient``: one flag per example; ``caps``: per example, each sentence's moves
    (``beam_search.finals``); ``done(n)`` as there.
    """
    if reranker is None:
        return [b[0] for b in beam_search.finals(policy, examples, beam, done=done, reorient=reorient,
                                                 caps=caps)]
    return chosen(scored_beams(policy, (reranker.model, reranker.vocab), examples, beam, done, reorient,
                               caps), examples, reranker)


def chosen(scored, examples, reranker):
    """The hypothesis ``reranker`` chooses from each scored beam (``scored_beams`` of ``examples``)."""
    return [s.hypotheses[rerank.choose(s, *reranker.weight_for(len(words)))]
            for s, (*_, words) in zip(scored, examples)]


def warm(policy, reranker=None):
    """Decode a short instruction on the demo world, reoriented, so that no instruction pays for the first."""
    routes(policy, [(load_world('demo'), Pose(*DEFAULT_START), [['go']])], 2, [True], reranker)
