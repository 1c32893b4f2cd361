"""The planner's ``follow_instruction`` action (``msg_docs/follow_instruction.md``).

A goal (law_nav_interfaces/action/FollowInstruction: an id and a text) takes the path of a
``/instruction`` message with that id: the planner's busy policy, its one ``/outcome``. The goal
gets a feedback message per move and the outcome as its result; cancelling it ends the
instruction ``preempted``. A goal that arrives while the planner is inactive is rejected, and gets
its ``rejected`` outcome on ``/outcome`` as an instruction would.
"""
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from law_nav import wire
from law_nav_sim import interface, typed

CANCELED = 'canceled by its action client'


def instruction(goal):
    """The /instruction data of a goal: its text, with its id unless that is '' (an automatic one)."""
    return wire.instruction(goal.text, goal.id or None)


class Goal:
    """One accepted goal, as the watch of its instruction (``law_nav.planner.jobs.Job``)."""

    def __init__(self, handle, wake):
        """Follow ``handle``; ``wake()`` wakes the executor that awaits ``self.outcome``."""
        self.handle, self.outcome, self._wake = handle, Future(), wake

    def step(self, action, pose, sentence):
        """A move of the instruction: one feedback message (from the planner's worker thread)."""
        self.handle.publish_feedback(typed.FollowInstruction.Feedback(
            action=action, pose=typed.cell_pose(pose), sentence=sentence))

    def ended(self, outcome):
        """The instruction's outcome was sent: the goal ends with it."""
        self.outcome.set_result(outcome)
        self._wake()


class FollowServer:
    """The ``follow_instruction`` action server of a planner node.

    ``instruct(data, watch)`` hands the data of an instruction to the planner (as the node does a
    ``/instruction`` message: it answers ``rejected`` while inactive), ``active()`` tells whether
    it follows instructions, ``cancel(watch, reason)`` ends the one ``watch`` follows.
    """

    def __init__(self, node, instruct, active, cancel):
        """Serve the action on ``node``."""
        self._node, self._instruct, self._active, self._cancel = node, instruct, active, cancel
        self._goals = {}   # goal uuid: Goal, while its instruction runs
        self._server = ActionServer(node, typed.FollowInstruction, interface.FOLLOW_INSTRUCTION,
                                    self._execute, goal_callback=self._on_goal,
                                    cancel_callback=self._on_cancel)

    def _on_goal(self, goal):
        if self._active():
            return GoalResponse.ACCEPT
        self._instruct(instruction(goal), None)   # its rejected outcome, as for an /instruction
        return GoalResponse.REJECT

    def _on_cancel(self, handle):
        goal = self._goals.get(bytes(handle.goal_id.uuid))
        if goal is not None:
            self._cancel(goal, CANCELED)
        return CancelResponse.ACCEPT

    async def _execute(self, handle):
        goal = Goal(handle, self._node.executor.wake)
        key = bytes(handle.goal_id.uuid)
        self._goals[key] = goal
        self._instruct(instruction(handle.request), goal)
        if handle.is_cancel_requested:   # before it was handed over
            self._cancel(goal, CANCELED)
        try:
            outcome = await goal.outcome
        finally:
            del self._goals[key]
        if handle.is_cancel_requested and outcome['status'] == 'preempted':
            handle.canceled()
        elif outcome['status'] == 'stopped':
            handle.succeed()
        else:
            handle.abort()
        return typed.FollowInstruction.Result(outcome=typed.outcome(outcome))

    def destroy(self):
        """Stop serving the action."""
        self._server.destroy()
