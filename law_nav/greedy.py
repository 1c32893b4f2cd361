"""Greedy decoding: at each step take the most probable action that is not into a wall.

``decode`` follows many instructions at once: each step is one (members x sentences) batch, and
rows that stopped or ran out of steps leave the batch. ``SentenceFollower`` is the planner's live
path, one step at a time on observations the caller supplies; ``follow`` runs it offline. Both
take the same decisions (``test/test_batched_decode.py``).
"""
import torch

from law_nav.policy import (
    MAX_STEPS,
    WORDS,
    best_action,
    by_length,
    ensemble_probs,
    member_probs,
    padded,
    without_walls,
)
from law_nav.pose_table import worlds_table
from law_nav_sim.interface import DEFAULT_START
from law_nav_sim.observation import observe
from law_nav_sim.world import ACTIONS, Pose, load_world

COMPACT = 0.75   # a batch is compacted once at most this fraction of its columns still walks
STOP = ACTIONS.index('stop')


class SentenceFollower:
    """Greedy decoding of one sentence, one step at a time, on observations the caller supplies.

    ``follow`` below feeds it ``observe(world, pose)``; the planner node feeds it the ``view`` of
    each live observation from the sim. Both take the same decisions from the same views.
    """

    def __init__(self, policy, tokens, max_steps=MAX_STEPS):
        """Encode ``tokens`` and start the decoder; at most ``max_steps`` moves before ``stop``."""
        self.policy, self.steps_left = policy, max_steps
        self.sentence = policy.encode(tokens)
        self.state = policy.start(self.sentence)

    def decide(self, view):
        """Return the next action for ``view``: a move, ``stop``, or None once out of steps."""
        if self.steps_left == 0:
            return None
        probs, self.state = self.policy.step(self.sentence, self.state, [view])
        action = best_action(probs[0], view['forward']['blocked'])
        if action != 'stop':
            self.steps_left -= 1
        return action


def follow_sentence(policy, world, pose, tokens, max_steps=MAX_STEPS):
    """Follow one sentence from ``pose`` step by step; return (actions without the stop, poses, stopped)."""
    follower = SentenceFollower(policy, tokens, max_steps)
    actions, poses = [], [pose]
    while (action := follower.decide(observe(world, pose))) not in ('stop', None):
        pose, _ = world.step(pose, action)
        actions.append(action)
        poses.append(pose)
    return actions, poses, action == 'stop'


def follow(policy, world, pose, sentences, max_steps=MAX_STEPS):
    """The planner's step-by-step decoder offline: follow sentences one after another from ``pose``."""
    actions, poses = [], [pose]
    for tokens in sentences:
        more, passed, _ = follow_sentence(policy, world, poses[-1], tokens, max_steps)
        actions += more
        poses += passed[1:]
    return actions, poses


@torch.inference_mode()
def walk(model, table, memory, start, max_steps=MAX_STEPS, ensemble=True):
    """Greedy walks of B sentences on ``table`` rows, from rows ``start``.

    ``memory`` is the encoded batch (M, B, N). With ``ensemble`` the members' probabilities are
    averaged and every sentence takes one walk (rows (1, B)); otherwise each member walks alone
    (rows (M, B)). Return (moves (T, G, B): action ids, -1 once stopped; final rows (G, B);
    stopped (G, B): False where the walk ran out of steps).
    """
    probs_of = ensemble_probs if ensemble else member_probs
    rows = start.expand(1 if ensemble else model.members, -1).clone()
    final, stopped = rows.clone(), torch.zeros_like(rows, dtype=torch.bool)
    moves = torch.full((max_steps, *rows.shape), -1)
    state = model.initial_state(memory)
    live = torch.arange(rows.shape[1])              # batch columns where some walk goes on
    done = stopped.clone()
    for t in range(max_steps):
        y = table.features[rows].expand(model.members, -1, -1)
        q, state = model.step(memory, state, y)
        probs = without_walls(probs_of(q), table.blocked[rows])
        action = probs.argmax(-1)
        done |= action == STOP
        moves[t][:, live] = torch.where(done, -1, action)
        rows = torch.where(done, rows, table.next[rows, action])
        final[:, live], stopped[:, live] = rows, done
        keep = ~done.all(0)
        if not keep.any():
            break
        if keep.sum() <= COMPACT * len(keep):         # drop finished columns now and then
            live, rows, done = live[keep], rows[:, keep], done[:, keep]
            memory, state = memory.select(keep), tuple(s[:, keep] for s in state)
    return moves, final, stopped


def decode(policy, examples, max_steps=MAX_STEPS, words=WORDS, done=None):
    """Follow many instructions at once; ``examples`` are (world, start pose, sentences).

    Return one (actions, poses) per example, exactly as ``follow`` returns it. Sentence k of every
    example is decoded from where sentence k - 1 ended, sentences of similar length together;
    ``done(n)`` is called after each group of n sentences.
    """
    if not examples:
        return []
    table = worlds_table(examples)
    out = [([], [pose]) for _, pose, _ in examples]
    nxt = table.next.tolist()
    for k, todo in by_length(policy.vocab, examples, words):
        tokens, lengths = padded(policy.vocab, [examples[i][2][k] for i in todo])
        rows = [table.index(examples[i][0], out[i][1][-1]) for i in todo]
        moves, _, _ = walk(policy.model, table, policy.memory(tokens, lengths), torch.tensor(rows), max_steps)
        for step in moves[:, 0].tolist():
            for b, a in enumerate(step):
                if a >= 0:
                    rows[b] = nxt[rows[b]][a]
                    actions, poses = out[todo[b]]
                    actions.append(ACTIONS[a])
                    poses.append(table.poses[rows[b]][1])
        if done is not None:
            done(len(todo))
    return out


def greedy_rows(model, table, data, max_steps=MAX_STEPS, words=WORDS):
    """Each member walks greedily on its own over ``data``; return the final rows (M, B).

    The walks are ``greedy.walk``'s (what ``greedy.follow`` does with each member alone), in groups
    of sentences of similar length of at most ``words`` word slots each.
    """
    M, final = model.members, data.start.expand(model.members, -1).clone()
    groups, group = [], []
    for i in torch.argsort(data.lengths, stable=True).tolist():
        if group and (len(group) + 1) * int(data.lengths[i]) > words:
            groups.append(group)
            group = []
        group.append(i)
    for index in map(torch.tensor, groups + [group]):
        N = int(data.lengths[index].max())
        with torch.inference_mode():
            tokens = data.tokens[index, :N]
            memory = model.encode(tokens.expand(M, *tokens.shape), data.lengths[index].expand(M, -1))
        final[:, index] = walk(model, table, memory, data.start[index], max_steps, ensemble=False)[1]
    return final


def warm(policy):
    """Take one decision on the demo world's start view, so that no instruction pays for the first."""
    SentenceFollower(policy, ['go'], 1).decide(observe(load_world('demo'), Pose(*DEFAULT_START)))
