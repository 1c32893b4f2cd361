"""Beam search: keep the k most probable action sequences, each with its own decoder state and pose.

A hypothesis' score is the sum of log P(a_t | y_t, x_1:N) over its actions (eq. 3). At each step
every live hypothesis observes the world from its own pose and is extended by each action except
``forward`` into a wall; the k best extensions survive, those ending in ``stop`` are finished.
Multi-sentence: sentence by sentence, the next sentence's beam is seeded with the previous
sentence's k best finished hypotheses (scores carry over). The decoder restarts at every sentence,
so two hypotheses that end a sentence on the same pose have the same future: only the better one is
kept, and the beam holds k distinct end poses. With k = 1 this is exactly greedy.follow.
"""
from typing import NamedTuple

from law_nav.greedy import MAX_STEPS
from law_nav.model import ACTIONS
from law_nav_sim.observation import observe


class Hypothesis(NamedTuple):
    """A partial path: total log-probability, actions so far (no stop) and poses (start first)."""

    score: float
    actions: list
    poses: list


def search_sentence(policy, world, seeds, tokens, beam=10, max_steps=MAX_STEPS):
    """Extend each seed hypothesis through one sentence; return up to ``beam`` finished, best first.

    Of the finished hypotheses that end on the same pose only the best is returned.
    """
    sentence = policy.encode(tokens)
    live, state, finished = list(seeds), policy.start(sentence, len(seeds)), []
    for _ in range(max_steps):
        observations = [observe(world, h.poses[-1]) for h in live]
        probs, state = policy.step(sentence, state, observations)
        logp = probs.clamp_min(1e-30).log().tolist()
        candidates = [(h.score + logp[i][a], i, a) for i, h in enumerate(live) for a in range(len(ACTIONS))
                      if not (ACTIONS[a] == 'forward' and observations[i]['forward']['blocked'])]
        candidates.sort(key=lambda c: -c[0])
        keep = []
        for score, i, a in candidates[:beam]:
            h = live[i]
            if ACTIONS[a] == 'stop':
                finished.append(Hypothesis(score, h.actions, h.poses))
            else:
                pose, _ = world.step(h.poses[-1], ACTIONS[a])
                keep.append((i, Hypothesis(score, h.actions + [ACTIONS[a]], h.poses + [pose])))
        finished.sort(key=lambda h: -h.score)
        if not keep or (len(finished) >= beam and finished[beam - 1].score >= keep[0][1].score):
            live = []      # no live hypothesis can overtake the k best finished ones
            break
        index = [i for i, _ in keep]
        state = tuple(s[:, index] for s in state)
        live = [h for _, h in keep]
    finished += live                  # the step cap ends runaway hypotheses where they are
    best = {}
    for h in sorted(finished, key=lambda h: -h.score):
        best.setdefault(h.poses[-1], h)
    return list(best.values())[:beam]


def follow(policy, world, pose, sentences, beam=10, max_steps=MAX_STEPS):
    """Follow sentences one after another from ``pose``; return the best (actions, poses)."""
    beams = [Hypothesis(0.0, [], [pose])]
    for tokens in sentences:
        beams = search_sentence(policy, world, beams, tokens, beam, max_steps)
    return beams[0].actions, beams[0].poses
