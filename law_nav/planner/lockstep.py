"""Lock-step with the sim: each action waits for the observation that answers it.

``LockStep`` keeps the newest observation, the action still unanswered and the resets seen, under one
condition variable; ``law_nav.planner.worker.Planner`` builds on it (its queue shares the condition).
"""
import threading
import time

from law_nav.planner.jobs import Interrupted
from law_nav_sim.episode import observation_problem

POLL = 0.05          # seconds between re-checks of conditions nobody notifies (a /action match)


def answers(observation, seq, action):
    """Whether ``observation`` answers ``action``, sent when observation ``seq`` was the latest.

    The answer is the first later observation that echoes the action: observations answering
    other clients' messages on /action are skipped. A reset with a seq not above ``seq`` comes
    from a restarted sim, which never got the action: it is void, and the reset answers it. A
    reset of the same sim (a higher seq) does not: the action is still on its way to the sim,
    which executes it in the new episode and answers it late.
    """
    if observation.get('result') == 'reset':
        return observation['seq'] <= seq
    return observation['seq'] > seq and observation.get('last_action') == action


class LockStep:
    """The sim as the planner sees it: ``observe`` feeds it, ``_act`` sends one action and waits.

    ``send_action(word)`` publishes one action; ``can_send()`` tells whether the sim listens to
    actions yet; ``log(text)`` reports malformed observations; the ``observation_timeout`` of a job's
    settings bounds its every wait.
    """

    def __init__(self, send_action, can_send, log):
        """Nothing seen yet."""
        self._send_action, self._can_send, self._log = send_action, can_send, log
        self._cv = threading.Condition()
        self._latest = None      # the newest observation
        self._unanswered = None  # (seq it was decided on, action) for an action still unanswered
        self._answer = None      # the observation that answered the last action
        self._resets = 0         # reset observations received (a /reset call or a sim restart)
        self._reset_seq = None   # the seq of the last of them
        self._closing = False

    def observe(self, observation):
        """Take one /observation dict; older or repeated ones are ignored, malformed ones logged."""
        if problem := observation_problem(observation):
            self._log(f'ignored a malformed /observation: {problem}')
            return
        with self._cv:
            if not self._is_news(observation):
                return
            skipped = self._latest is not None and observation['seq'] > self._latest['seq'] + 1
            self._latest = observation
            if observation.get('result') == 'reset':
                self._resets, self._reset_seq = self._resets + 1, observation['seq']
            if self._unanswered is not None and (answers(observation, *self._unanswered) or
                                                 (skipped and observation.get('result') == 'reset')):
                # (a reset after observations this planner never got: the answer may be one)
                self._unanswered, self._answer = None, observation
            self._cv.notify_all()

    def _is_news(self, observation):
        """A higher ``seq``, or a reset that is not the latest again: a restarted sim counts from 1.

        The same sim never sends an observation twice, so a reset equal to the latest one while an
        action waits for its answer comes from a new sim too.
        """
        latest = self._latest
        if latest is None or observation['seq'] > latest['seq']:
            return True
        return observation.get('result') == 'reset' and \
            (observation != latest or self._unanswered is not None)

    def _is_current(self, job):
        """A condition: the newest observation answers every action sent and is new enough."""
        return lambda: self._latest is not None and self._unanswered is None and \
            self._latest['seq'] >= job.min_seq

    def _act(self, run, action):
        """Send ``action`` once the sim listens; return the observation that answers it.

        A reset observation since the run started (before the action is sent, or while it waits
        for its answer) ends the run ``preempted``: the sim's episode is not the run's any more.
        """
        self._wait(run.job, self._can_send, 'match')
        with self._cv:
            if run.job.cancel:
                raise Interrupted('preempted', run.job.cancel)
            self._check_reset(run)
            self._unanswered = (self._latest['seq'], action)
        self._send_action(action)
        self._wait(run.job, lambda: self._unanswered is None or self._resets != run.resets)
        with self._cv:
            self._check_reset(run)
            return self._answer

    def _check_reset(self, run):
        """Raise Interrupted (preempted) if a reset observation arrived since ``run`` started."""
        if self._resets != run.resets:
            raise Interrupted('preempted', f'the sim was reset or restarted mid-run (observation '
                                           f'seq {self._reset_seq}): the instruction was abandoned')

    def _wait(self, job, done, what='observation'):
        """Wait until ``done()``, the job is preempted, or the observation timeout.

        Return the latest observation and the number of resets so far, as they were at that moment.
        """
        timeout = job.settings.observation_timeout
        deadline = time.monotonic() + timeout
        with self._cv:
            while not done():
                if job.cancel or self._closing:
                    raise Interrupted('preempted', job.cancel or 'the planner is shutting down')
                left = deadline - time.monotonic()
                if left <= 0:
                    raise Interrupted('timeout', self._why_waiting(what, job, timeout))
                self._cv.wait(min(left, POLL))
            return self._latest, self._resets

    def _why_waiting(self, what, job, timeout):
        if what == 'match':
            return f'the sim did not subscribe to /action within {timeout} s: is it running?'
        if self._latest is None:
            return f'no observation on /observation within {timeout} s: is the sim running?'
        if self._unanswered is not None:
            seq, action = self._unanswered
            return (f'no observation answered action {action!r} (sent after observation seq {seq}) '
                    f'within {timeout} s: is the sim running?')
        return (f'no observation with seq >= {job.min_seq} (min_seq) within {timeout} s; the '
                f'latest is seq {self._latest["seq"]}')
