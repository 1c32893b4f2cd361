"""Beam search: keep the k most probable action sequences, each with its own decoder state and pose.

A hypothesis' score is the sum of log P(a_t | y_t, x_1:N) over its actions (eq. 3). At each step
every live hypothesis observes the world from its own pose and is extended by each action except
``forward`` into a wall; the k best extensions survive, those ending in ``stop`` are finished.
Multi-sentence: sentence by sentence, the next sentence's beam is seeded with the previous
sentence's k best finished hypotheses (scores carry over). The decoder restarts at every sentence,
so two hypotheses that end a sentence on the same pose have the same future: only the better one is
kept, and the beam holds k distinct end poses. With k = 1 this is exactly greedy.follow.

Reorientation (``reorient``): a sentence whose start heading is unknown is searched from its pose
turned to face each of the four headings, the turns free (score 0), so the search, not the corpus
convention, decides which way the route starts; the result is the same from every start heading.

Many searches run at once: the live hypotheses of all sentences are one batch per step, their
poses rows of a ``PoseTable`` (the world simulation is a table look-up); the choice of the k best
is made per sentence, exactly as for a sentence alone.
"""
from typing import NamedTuple

import torch

from law_nav.policy import MAX_STEPS, WORDS, by_length, ensemble_probs, into_wall, padded
from law_nav.pose_table import worlds_table
from law_nav_sim.world import ACTIONS

BEAM_WORDS = WORDS // 4   # word slots searched together by ``decode`` (each sentence with k hypotheses)
TURNS_TO_FACE = ((), ('right',), ('right', 'right'), ('left',))   # from a pose to each of the four headings


class Hypothesis(NamedTuple):
    """A partial path: total log-probability, actions so far (no stop) and poses (start first).

    ``starts``: where each sentence's actions begin (indices into ``actions``), as ``finals`` grows
    a hypothesis sentence by sentence.
    """

    score: float
    actions: list
    poses: list
    starts: tuple = ()

    def segments(self, turns=False):
        """One (actions, poses) per sentence, each segment's poses starting where it begins.

        The free turns of a reoriented start (``start_beam``) come before the first sentence; with
        ``turns`` they open the first segment (what a robot executes), else they are left out (what
        the sentence describes).
        """
        begins = ((0,) + self.starts[1:]) if turns else self.starts
        ends = self.starts[1:] + (len(self.actions),)
        return [(self.actions[a:b], self.poses[a:b + 1]) for a, b in zip(begins, ends)]


class Search:
    """One sentence's search: its live hypotheses (with their table rows) and finished ones."""

    def __init__(self, world, seeds, max_steps):
        """Start from ``seeds`` (hypotheses ending where the sentence starts)."""
        self.world, self.live, self.max_steps, self.finished = world, list(seeds), max_steps, []

    def extend(self, logp, blocked, beam, rows, nxt, table):
        """Keep the ``beam`` best extensions; return the indices (into ``live``) of the parents kept."""
        candidates = [(h.score + logp[i][a], i, a) for i, h in enumerate(self.live)
                      for a in range(len(ACTIONS)) if not into_wall(a, blocked[i])]
        candidates.sort(key=lambda c: -c[0])
        keep = []
        for score, i, a in candidates[:beam]:
            h = self.live[i]
            if ACTIONS[a] == 'stop':
                self.finished.append(h._replace(score=score))
            else:
                row = nxt[rows[i]][a]
                keep.append((i, h._replace(score=score, actions=h.actions + [ACTIONS[a]],
                                           poses=h.poses + [table.poses[row][1]])))
        self.finished.sort(key=lambda h: -h.score)
        if not keep or (len(self.finished) >= beam and self.finished[beam - 1].score >= keep[0][1].score):
            self.live = []      # no live hypothesis can overtake the k best finished ones
            return []
        self.live = [h for _, h in keep]
        return [i for i, _ in keep]

    def best(self, beam):
        """Up to ``beam`` finished hypotheses, best first; of those ending on one pose only the best.

        Hypotheses still live when the last step is over count as finished where they are.
        """
        best = {}
        for h in sorted(self.finished + self.live, key=lambda h: -h.score):
            best.setdefault(h.poses[-1], h)
        return list(best.values())[:beam]


def start_beam(world, pose, reorient=False):
    """The hypotheses a search starts from: ``pose``, or ``pose`` turned each of the four ways.

    With ``reorient`` each of the four is ``pose`` turned to face one heading, its turns taken and
    free (score 0), in the order of the headings they face, so that the search (ties included) is
    the same whichever way ``pose`` faces.
    """
    beam = []
    for turns in TURNS_TO_FACE if reorient else ((),):
        poses = [pose]
        for turn in turns:
            poses.append(world.step(poses[-1], turn)[0])
        beam.append(Hypothesis(0.0, list(turns), poses))
    return sorted(beam, key=lambda h: h.poses[-1].heading)   # by the heading faced: the same search from any


@torch.inference_mode()
def search(policy, problems, beam=10, table=None):
    """Extend the seeds of each problem (world, seeds, tokens, max_steps) through its sentence.

    Return, per problem, up to ``beam`` finished hypotheses, best first, one per end pose. The
    hypotheses are a (members, sentences, slots) batch: sentence j's live ones fill its first
    slots, and every slot of j attends over j's memory (a view, not a copy).
    """
    table = table or worlds_table(problems)
    model, nxt, blocked = policy.model, table.next.tolist(), table.blocked.tolist()
    searches = [Search(world, seeds, cap) for world, seeds, _, cap in problems]
    memory = policy.memory(*padded(policy.vocab, [tokens for _, _, tokens, _ in problems]))
    current = list(range(len(searches)))        # the sentences in the batch, in order
    slots = max(len(s.live) for s in searches)
    state = tuple(x[:, :, None].expand(-1, -1, slots, -1) for x in model.initial_state(memory))
    for t in range(max(cap for *_, cap in problems)):
        for s in searches:
            if t == s.max_steps:                 # out of steps: the live ones count as they are
                s.finished, s.live = s.finished + s.live, []
        if not all(searches[j].live for j in current):
            alive = [i for i, j in enumerate(current) if searches[j].live]
            if not alive:
                break
            current = [current[i] for i in alive]
            memory, state = memory.select(alive), tuple(x[:, alive] for x in state)
        rows = [[table.index(searches[j].world, h.poses[-1]) for h in searches[j].live] for j in current]
        slots = max(map(len, rows))
        grid = torch.tensor([r + [r[0]] * (slots - len(r)) for r in rows])       # (S, K), padded
        logits, state = model.step(memory.slots(), tuple(x[:, :, :slots] for x in state),
                                   table.features[grid].expand(model.members, -1, -1, -1))
        logp = ensemble_probs(logits)[0].clamp_min(1e-30).log().tolist()
        parents = []
        for j, r, lp in zip(current, rows, logp):
            kept = searches[j].extend(lp[:len(r)], [blocked[x] for x in r], beam, r, nxt, table)
            parents.append(kept or [0])
        width = max(map(len, parents))
        flat = torch.tensor([j * slots + p for j, ps in enumerate(parents)
                             for p in ps + [ps[0]] * (width - len(ps))])
        M, S = model.members, len(current)
        state = tuple(x.reshape(M, S * slots, -1)[:, flat].view(M, S, width, -1) for x in state)
    return [s.best(beam) for s in searches]


def search_sentence(policy, world, seeds, tokens, beam=10, max_steps=MAX_STEPS):
    """``search`` of one sentence alone: up to ``beam`` finished hypotheses grown from ``seeds``."""
    return search(policy, [(world, seeds, tokens, max_steps)], beam)[0]


def decode(policy, examples, beam=10, max_steps=MAX_STEPS, words=BEAM_WORDS, done=None, reorient=None):
    """Beam-search many instructions (world, start pose, sentences) at once; return (actions, poses) each.

    Exactly what searching each example alone gives: the best of ``finals``.
    """
    return [(b[0].actions, b[0].poses) for b in finals(policy, examples, beam, max_steps, words, done,
                                                       reorient)]


def finals(policy, examples, beam=10, max_steps=MAX_STEPS, words=BEAM_WORDS, done=None, reorient=None,
           caps=None):
    """Each example's final beam: up to ``beam`` hypotheses, best first, one per end pose.

    Each hypothesis knows where its sentences start (``Hypothesis.segments``; the free turns of a
    reoriented start come before the first sentence). Sentence k of every example is searched from
    the beam sentence k - 1 left, sentences of similar length in one ``search``; ``done(n)`` is
    called after each group of n sentences. ``reorient``: one flag per example (``start_beam``).
    ``caps``: per example, the moves each sentence may take (default ``max_steps`` each).
    """
    if not examples:
        return []
    table = worlds_table(examples)
    reorient = reorient or [False] * len(examples)
    caps = caps or [[max_steps] * len(sentences) for *_, sentences in examples]
    beams = [start_beam(world, pose, turn) for (world, pose, _), turn in zip(examples, reorient)]
    for k, todo in by_length(policy.vocab, examples, words):
        seeds = [[h._replace(starts=h.starts + (len(h.actions),)) for h in beams[i]] for i in todo]
        found = search(policy, [(examples[i][0], h, examples[i][2][k], caps[i][k])
                                for i, h in zip(todo, seeds)], beam, table)
        for i, hypotheses in zip(todo, found):
            beams[i] = hypotheses
        if done is not None:
            done(len(todo))
    return beams


def follow(policy, world, pose, sentences, beam=10, max_steps=MAX_STEPS):
    """Follow sentences one after another from ``pose``; return the best (actions, poses)."""
    return decode(policy, [(world, pose, sentences)], beam, max_steps)[0]

