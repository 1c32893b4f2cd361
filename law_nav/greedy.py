"""Greedy decoding: at each step take the most probable action that is not into a wall."""
from law_nav.policy import best_action
from law_nav_sim.observation import observe

MAX_STEPS = 50   # per sentence; ends runaway hypotheses


class SentenceFollower:
    """Greedy decoding of one sentence, one step at a time, on observations the caller supplies.

    The offline decoder below feeds it ``observe(world, pose)``; the planner node feeds it the
    ``view`` of each live observation from the sim. Both take the same decisions from the same views.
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
    """Follow one sentence from ``pose``; return (actions without the final stop, poses, stopped)."""
    follower = SentenceFollower(policy, tokens, max_steps)
    actions, poses = [], [pose]
    while (action := follower.decide(observe(world, pose))) not in ('stop', None):
        pose, _ = world.step(pose, action)
        actions.append(action)
        poses.append(pose)
    return actions, poses, action == 'stop'


def follow(policy, world, pose, sentences, max_steps=MAX_STEPS):
    """Follow sentences one after another from ``pose``; return (actions, poses)."""
    actions, poses = [], [pose]
    for tokens in sentences:
        more, passed, _ = follow_sentence(policy, world, poses[-1], tokens, max_steps)
        actions += more
        poses += passed[1:]
    return actions, poses
