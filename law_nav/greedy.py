"""Greedy decoding: at each step take the most probable action that is not into a wall."""
from law_nav.policy import best_action
from law_nav_sim.observation import observe

MAX_STEPS = 50   # per sentence; ends runaway hypotheses


def follow_sentence(policy, world, pose, tokens, max_steps=MAX_STEPS):
    """Follow one sentence from ``pose``; return (actions without the final stop, poses, stopped)."""
    sentence = policy.encode(tokens)
    state = policy.start(sentence)
    actions, poses = [], [pose]
    for _ in range(max_steps):
        observation = observe(world, pose)
        probs, state = policy.step(sentence, state, [observation])
        action = best_action(probs[0], observation['forward']['blocked'])
        if action == 'stop':
            return actions, poses, True
        pose, _ = world.step(pose, action)
        actions.append(action)
        poses.append(pose)
    return actions, poses, False


def follow(policy, world, pose, sentences, max_steps=MAX_STEPS):
    """Follow sentences one after another from ``pose``; return (actions, poses)."""
    actions, poses = [], [pose]
    for tokens in sentences:
        more, passed, _ = follow_sentence(policy, world, poses[-1], tokens, max_steps)
        actions += more
        poses += passed[1:]
    return actions, poses
