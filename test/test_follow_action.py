"""The planner's follow_instruction action and the typed topics, as a user's rclpy client meets them.

A real ``rclpy.action.ActionClient`` over DDS, against a sim and a planner in their own processes,
with law_nav_interfaces as ``./run.sh`` builds it into the venv.
"""
import json
import sys

from action_msgs.msg import GoalStatus
from helpers.graph import AT_WALL, PATIENT, TIMEOUT, WALK, client, paused, running
from helpers.lifecycle import Lifecycle
from helpers.models import walker
from helpers.processes import sim_process
from lifecycle_msgs.msg import Transition
from rclpy.action import ActionClient
from std_msgs.msg import String

from law_nav_interfaces.action import FollowInstruction
from law_nav_interfaces.msg import Observation, Outcome
from law_nav_sim import interface

START = {'x': 0, 'y': 0, 'heading': 90}
# A node started so sees law_nav_interfaces as not installed (an import of it raises ImportError)
WITHOUT_INTERFACES = ("import sys; sys.modules['law_nav_interfaces'] = None; "
                      "from {} import main; sys.exit(main())")
STEPS = [{'x': 1, 'y': 0, 'heading': 90}, {'x': 2, 'y': 0, 'heading': 90}, AT_WALL]


def pose(p):
    return {'x': p.x, 'y': p.y, 'heading': p.heading}


class Follower:
    """An ActionClient of the planner on client ``c``, with every /outcome (JSON and typed) it sees."""

    def __init__(self, c):
        self.c, self.outcomes, self.typed, self.observations = c, [], [], []
        self.action = ActionClient(c, FollowInstruction, interface.FOLLOW_INSTRUCTION)
        interface.subscription(c, String, interface.OUTCOME,
                               lambda m: self.outcomes.append(json.loads(m.data)))
        interface.subscription(c, Outcome, interface.OUTCOME_TYPED, self.typed.append)
        interface.subscription(c, Observation, interface.OBSERVATION_TYPED, self.observations.append)
        c.spin_until(lambda: self.action.server_is_ready(), 'the follow_instruction action server', TIMEOUT)

    def send(self, text, ident):
        """Send a goal; return (its goal handle, the feedback list that fills as it runs)."""
        feedback = []
        sent = self.action.send_goal_async(FollowInstruction.Goal(id=ident, text=text),
                                           feedback_callback=lambda m: feedback.append(m.feedback))
        return self.c.call(sent, f'goal {ident} answered', TIMEOUT), feedback

    def result(self, handle):
        return self.c.call(handle.get_result_async(), 'goal result', TIMEOUT)

    def outcomes_of(self, ident):
        return [o for o in self.outcomes if o['id'] == ident]


def test_goal_feedback_result_cancel_and_a_rejected_goal_over_dds():
    with running(walker(), PATIENT) as (sim, _, c):
        follow = Follower(c)
        seq = c.reset_to([0, 0, 90])
        handle, feedback = follow.send('go forward', 'g1')
        assert handle.accepted
        done = follow.result(handle)
        assert done.status == GoalStatus.STATUS_SUCCEEDED
        out = done.result.outcome
        assert (out.id, out.status, list(out.actions)) == ('g1', 'stopped', WALK)
        assert [pose(p) for p in out.poses] == [START, *STEPS] and pose(out.final_pose[0]) == AT_WALL
        assert out.final_seq > seq and out.sentences == 1
        c.spin_until(lambda: len(feedback) == 3 and follow.outcomes_of('g1'), 'feedback, /outcome', TIMEOUT)
        assert [(f.action, pose(f.pose), f.sentence) for f in feedback] == \
            [('forward', p, 0) for p in STEPS]
        [json_out] = follow.outcomes_of('g1')   # the goal's one outcome, also on /outcome
        assert (json_out['status'], json_out['actions'], json_out['final_seq']) == \
            ('stopped', WALK, out.final_seq)
        c.spin_until(lambda: any(t.id == 'g1' for t in follow.typed), '/outcome_typed of g1', TIMEOUT)
        assert [t for t in follow.typed if t.id == 'g1'] == [out]
        c.spin_until(lambda: any(o.seq == out.final_seq for o in follow.observations),
                     '/observation_typed', TIMEOUT)
        last = next(o for o in follow.observations if o.seq == out.final_seq)
        assert (last.result, last.last_action, pose(last.pose)) == ('stopped', 'stop', AT_WALL)
        assert last.view.forward.blocked and not last.view.behind.blocked
        assert last.view.behind.halls[0].floor == c.observation['view']['behind']['halls'][0]['floor']

        c.reset_to([0, 0, 90])
        with paused(sim):   # the run waits for the answer to its first action: then it is cancelled
            seen = len(c.actions)
            handle, feedback = follow.send('go forward', 'g2')
            c.spin_until(lambda: len(c.actions) > seen, 'the first action of g2', TIMEOUT)
            assert c.call(handle.cancel_goal_async(), 'cancel answered', TIMEOUT).goals_canceling
        done = follow.result(handle)
        assert done.status == GoalStatus.STATUS_CANCELED
        assert (done.result.outcome.status, done.result.outcome.reason) == \
            ('preempted', 'canceled by its action client')
        c.spin_until(lambda: follow.outcomes_of('g2'), '/outcome of g2', TIMEOUT)
        assert [o['status'] for o in follow.outcomes_of('g2')] == ['preempted']

        handle, _ = follow.send('', 'g3')   # no words: accepted, then the planner rejects it
        done = follow.result(handle)
        assert done.status == GoalStatus.STATUS_ABORTED and done.result.outcome.status == 'rejected'
        assert 'no words' in done.result.outcome.reason

        life = Lifecycle(c)
        assert life.transition(Transition.TRANSITION_DEACTIVATE)
        handle, _ = follow.send('go forward', 'g4')
        assert not handle.accepted
        c.spin_until(lambda: follow.outcomes_of('g4'), '/outcome of the rejected goal', TIMEOUT)
        [rejected] = follow.outcomes_of('g4')
        assert rejected['status'] == 'rejected' and 'inactive' in rejected['reason']
        assert [o['id'] for o in follow.outcomes] == ['g1', 'g2', 'g3', 'g4']   # one each


def test_without_law_nav_interfaces_the_json_topics_serve_and_one_line_says_why():
    sim = [sys.executable, '-c', WITHOUT_INTERFACES.format('law_nav_sim.sim_node')]
    planner = [sys.executable, '-c', WITHOUT_INTERFACES.format('law_nav.ros.planner_node')]
    with sim_process(command=sim) as sim_child, \
            sim_process(f'model:={walker()}', 'decode:=greedy', command=planner) as planner_child, \
            client() as c:
        assert c.instruct('go forward', TIMEOUT)['actions'] == WALK
        names = [name for name, _ in c.get_topic_names_and_types()]
        for typed in (interface.OUTCOME_TYPED, interface.OBSERVATION_TYPED):
            assert f'/{typed.name}' not in names
        assert not ActionClient(c, FollowInstruction, interface.FOLLOW_INSTRUCTION).server_is_ready()
        [off] = [line for line in planner_child.output().splitlines() if 'follow_instruction' in line]
        assert 'the follow_instruction action and /outcome_typed are off: law_nav_interfaces is not ' \
            'installed' in off and '/instruction and /outcome (JSON) serve every client' in off
        assert 'no /observation_typed: law_nav_interfaces is not installed' in sim_child.output()
