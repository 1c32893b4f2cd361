"""A /reset at a random point of a long run, over real DDS, many times: the run ends preempted.

The race (issue 12): the reset observation and the answer to the action in flight arrive close
together, in either order; whichever the planner sees last, the run must end ``preempted`` with
poses from before the reset only, and the next instruction must start from the sim's true state.
"""
import os
import random

from helpers.graph import TIMEOUT, planner_process
from helpers.models import wanderer
from helpers.processes import sim_process

from law_nav.ros.planner_client import planner_client
from law_nav_sim.world import Pose, load_world

# The wanderer never stops: 300 sentences x max_steps moves, so that the reset lands mid-run even
# when it takes a loaded machine seconds (with 30 sentences a CI run once finished all 150 first).
PARAGRAPH = ['go forward'] * 300
MAX_STEPS = 5
ROUNDS = int(os.environ.get('LAW_NAV_RESET_ROUNDS', 15))


def chained(world, outcome):
    """Whether each pose of the outcome follows from the one before by its action."""
    poses = [Pose(**p) for p in outcome['poses']]
    return all(world.step(a, action)[0] == b
               for a, b, action in zip(poses, poses[1:], outcome['actions']))


def last_reset(seen):
    """The seq of the last reset observation among ``seen`` ({seq: observation})."""
    return max(k for k, o in seen.items() if o['result'] == 'reset')


def test_a_reset_mid_run_always_preempts_and_the_next_run_starts_from_the_true_state():
    world, rng, seen = load_world('demo'), random.Random(12), {}
    with sim_process(), planner_process(wanderer(), f'max_steps:={MAX_STEPS}'), \
            planner_client('law_nav_test', on_observation=lambda o: seen.setdefault(o['seq'], o)) as c:
        c.wait_ready(TIMEOUT)
        c.wait_planner(TIMEOUT)
        seq = c.reset_to([0, 0, 90])
        for i in range(ROUNDS):
            wanted = len(c.actions) + rng.randint(1, 4 * MAX_STEPS)   # a random point of the run
            ident = c.send(PARAGRAPH, f'long-{i}', min_seq=seq)
            c.spin_until(lambda n=wanted: len(c.actions) >= n, f'actions of {ident}', TIMEOUT)
            assert c.reset().success
            c.spin_until(lambda s=seq: last_reset(seen) > s, 'the reset observation', TIMEOUT)
            reset = last_reset(seen)
            out = c.outcome(ident)
            assert out['status'] == 'preempted', (i, out['status'], out['reason'])
            assert f'reset or restarted mid-run (observation seq {reset})' in out['reason']
            assert out['poses'][0] == {'x': 0, 'y': 0, 'heading': 90} and chained(world, out), out
            assert out['final_seq'] < reset   # nothing after the reset is the run's
            # the next run starts after the reset from the sim's true state: the late answer to
            # an action in flight at the reset (executed in the new episode), if there was one
            nxt = c.instruct('go forward', TIMEOUT, ident=f'next-{i}', min_seq=reset)
            assert (nxt['status'], len(nxt['actions'])) == ('max_steps', MAX_STEPS), nxt
            assert chained(world, nxt), nxt
            last = nxt['final_seq']
            c.spin_until(lambda s=last: s in seen, 'its last observation', TIMEOUT)
            late = last - reset - MAX_STEPS
            assert late in (0, 1), nxt
            state = seen[reset + late]
            assert state['episode'] == seen[reset]['episode'] and state['result'] != 'rejected'
            assert nxt['poses'][0] == state['pose'], (late, nxt, state)
            assert seen[last]['pose'] == nxt['final_pose']
            seq = c.reset_to([0, 0, 90])
