"""The planner's logic, free of ROS: instructions in, one action at a time out, one outcome each.

``Planner`` runs instructions one after another on a worker thread, in lock-step with the sim: it
decides an action from the current observation, hands it to ``send_action``, and decides the next
one only from the observation that answers it (the first with a higher ``seq``). Every instruction
ends in exactly one outcome dict handed to ``send_outcome`` (``law_nav.wire``, ``msg_docs/outcome.md``).
``law_nav.ros.planner_node`` is a thin ROS adapter around it; any other transport can drive it too.
"""
import threading
import time
from collections import deque
from dataclasses import dataclass, field, fields

from law_nav import beam_search, wire
from law_nav.corpus import language, split_sentences
from law_nav.greedy import SentenceFollower
from law_nav.policy import MAX_STEPS
from law_nav.wire import AUTO_ID
from law_nav_sim.episode import observation_problem
from law_nav_sim.world import Pose, WorldError, load_world

DECODERS = ('greedy', 'beam')
BUSY_POLICIES = ('queue', 'preempt', 'reject')
POLL = 0.05          # seconds between re-checks of conditions nobody notifies (a /action match)
QUOTE = 200          # characters of an over-long instruction echoed back in its outcome
SHOW_UNKNOWN = 5     # unknown words named in a reason



def setting(default, about):
    """A Settings field with its description (the node turns each field into a ROS parameter)."""
    return field(default=default, metadata={'about': about})


@dataclass
class Settings:
    """How the planner decodes and schedules; every field is a parameter of the planner node."""

    decode: str = setting('greedy', 'greedy (the live observation decides each step) or beam '
                                    '(plan on a copy of the world, execute, replan on mismatch)')
    beam_width: int = setting(10, 'hypotheses kept by beam search (decode beam)')
    max_steps: int = setting(MAX_STEPS, 'moves per sentence before giving up on a stop')
    world: str = setting('', 'world to plan on for decode beam: grid, jelly, l, demo or a map '
                             "file; '' plans on the world named in the sim's observations")
    observation_timeout: float = setting(10.0, 'seconds to wait for the sim: for the observation '
                                               'that answers an action, or for a first one')
    busy_policy: str = setting('queue', 'what an instruction arriving mid-run does: queue (wait '
                                        'its turn), preempt (the running one ends preempted) or '
                                        'reject')
    queue_size: int = setting(10, 'instructions that may wait (busy_policy queue); more are '
                                  'rejected')
    max_chars: int = setting(10_000, 'longer instructions are rejected')
    attention: bool = setting(False, "add each decision's attention weights over the words to the "
                                     'outcome (one more model pass per sentence, after the run)')

    def problems(self):
        """Return what is wrong with these settings, as a list of sentences."""
        wrong = []
        if self.decode not in DECODERS:
            wrong.append(f'decode must be one of {", ".join(DECODERS)}, not {self.decode!r}')
        if self.busy_policy not in BUSY_POLICIES:
            wrong.append(f'busy_policy must be one of {", ".join(BUSY_POLICIES)}, '
                         f'not {self.busy_policy!r}')
        for name, low in (('beam_width', 1), ('max_steps', 1), ('queue_size', 0), ('max_chars', 1)):
            if getattr(self, name) < low:
                wrong.append(f'{name} must be at least {low}, not {getattr(self, name)}')
        if not self.observation_timeout > 0:
            wrong.append(f'observation_timeout must be positive, not {self.observation_timeout}')
        return wrong

    @classmethod
    def descriptions(cls):
        """Return {name: (default, description)} for every setting."""
        return {f.name: (f.default, f.metadata['about']) for f in fields(cls)}


@dataclass
class Job:
    """One instruction: its id, text and sentences, and the observation seq it must start from."""

    id: str
    text: str
    sentences: list
    min_seq: int = 0
    cancel: str = ''        # set when preempted: the reason
    finished: bool = False  # set once its outcome is sent


@dataclass
class Run:
    """What one instruction has done so far."""

    job: Job
    sentences: list
    resets: int = 0                              # the planner's reset count when it started
    actions: list = field(default_factory=list)
    poses: list = field(default_factory=list)    # dicts, start first
    replans: int = 0
    seq: int = None                              # of the last observation it used
    ends: list = field(default_factory=list)     # len(actions) when each finished sentence ended
    views: list = None                           # the views of the poses (kept for attention only)

    def saw(self, observation, action=None):
        """Record the observation the run starts from, or the one that answered move ``action``."""
        if action is not None:
            self.actions.append(action)
        self.poses.append(observation['pose'])
        if self.views is not None:
            self.views.append(observation['view'])
        self.seq = observation['seq']


class Interrupted(Exception):
    """A run ends early: ``status`` (timeout or preempted) and a reason."""

    def __init__(self, status, reason):
        """Keep the outcome status and reason."""
        super().__init__(reason)
        self.status, self.reason = status, reason


def parse_instruction(data, split=split_sentences):
    """Return (Job, problem) for the data of one /instruction message (``wire.parse_instruction``)."""
    found, problem = wire.parse_instruction(data, split)
    job = Job(found['id'], found['text'], found['sentences'])
    job.min_seq = found['min_seq']
    return job, problem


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


def count(n, noun):
    """``n`` and ``noun``, plural unless n is 1: '1 action', '3 actions'."""
    return f'{n} {noun}' + ('' if n == 1 else 's')


def pose_of(observation):
    """The observation's pose as a Pose."""
    return Pose(**observation['pose'])


def outcome(job, status, reason, run=None, max_chars=None):
    """The /outcome dict for ``job``, with what ``run`` did (nothing if not given)."""
    run = run or Run(job, [])
    text = job.text if max_chars is None or len(job.text) <= max_chars else \
        job.text[:QUOTE] + f'... ({len(job.text)} characters)'
    return wire.outcome(job.id, text, status, reason, run.actions, run.poses, run.seq,
                        len(run.sentences), run.replans)


class Planner:
    """Instructions in, actions out, in lock-step with the sim's observations.

    ``send_action(word)`` publishes one action; ``send_outcome(dict)`` publishes one outcome;
    ``can_send()`` tells whether the sim listens to actions yet (an action sent before it does is
    lost); ``log(text)`` reports internal errors; ``send_plan(poses)``, if given, gets the planned
    poses of each sentence as beam decoding starts executing it. Feed it with ``observe`` and
    ``instruct`` from any thread; ``close`` stops the worker.
    """

    def __init__(self, policy, settings, send_action, send_outcome, can_send=lambda: True,
                 log=print, send_plan=None):
        """Check the settings and the ``world`` they name (ValueError); start the worker thread."""
        if wrong := settings.problems():
            raise ValueError('; '.join(wrong))
        self.policy, self.settings = policy, settings
        self.language = language(policy.lang)   # how its instructions are read
        self._worlds = {settings.world: load_world(settings.world)} if settings.world else {}
        self._send_action, self._send_outcome, self._can_send, self._log = \
            send_action, send_outcome, can_send, log
        self._send_plan = send_plan or (lambda poses: None)
        self._cv = threading.Condition()
        self._latest = None      # the newest observation
        self._unanswered = None  # (seq it was decided on, action) for an action still unanswered
        self._answer = None      # the observation that answered the last action
        self._resets = 0         # reset observations received (a /reset call or a sim restart)
        self._reset_seq = None   # the seq of the last of them
        self._pending = deque()  # jobs waiting (the first is next)
        self._current = None     # the job running
        self._auto = 0           # automatic ids given so far
        self._closing = False
        self._thread = threading.Thread(target=self._work, name='planner', daemon=True)
        self._thread.start()

    # -- input -------------------------------------------------------------------------------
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

    def instruct(self, data):
        """Take the data of one /instruction message: run, queue, preempt or reject it."""
        with self._cv:
            job, problem = self._parse(data)
            ended = []
            if not problem:
                problem = self._admit(job, ended)
            if problem:
                ended.append(outcome(job, 'rejected', problem, max_chars=self.settings.max_chars))
            self._cv.notify_all()
        for done in ended:
            self._send_outcome(done)
        return job.id

    def _admit(self, job, ended):
        """Queue ``job`` under the busy policy; return why it is rejected, or ''."""
        s = self.settings
        if len(job.text) > s.max_chars:
            return f'instruction too long: {len(job.text)} characters (max_chars {s.max_chars})'
        if not any(self.language.tokenize(t) for t in job.sentences):
            return 'no words to follow: the instruction is empty, blank or has no letters or digits'
        busy = [j for j in [self._current, *self._pending] if j is not None]
        if busy and s.busy_policy == 'reject':
            return f'busy with instruction {busy[0].id} (busy_policy reject)'
        if busy and s.busy_policy == 'queue' and len(self._pending) >= s.queue_size:
            return f'queue full: {count(len(self._pending), "instruction")} waiting (queue_size ' \
                f'{s.queue_size})'
        if busy and s.busy_policy == 'preempt':
            for other in busy:
                other.cancel = f'preempted by instruction {job.id}'
            while self._pending:   # never started: they end here
                other = self._pending.popleft()
                ended.append(outcome(other, 'preempted', other.cancel))
        self._pending.append(job)
        return ''

    def _parse(self, data):
        """``parse_instruction`` in the model's language, with an automatic id if it has none."""
        job, problem = parse_instruction(data, self.language.split_sentences)
        if job.id is None:
            self._auto += 1
            job.id = f'{AUTO_ID}{self._auto}'
        return job, problem

    def reject(self, data, reason):
        """Answer the data of one /instruction message with a ``rejected`` outcome; return its id."""
        with self._cv:
            job, _ = self._parse(data)
        self._send_outcome(outcome(job, 'rejected', reason, max_chars=self.settings.max_chars))
        return job.id

    def preempt_all(self, reason, timeout=10.0):
        """End the running and every waiting instruction ``preempted`` for ``reason``.

        Wait until their outcomes are sent (at most ``timeout`` seconds); return whether they were.
        """
        with self._cv:
            ended = [outcome(job, 'preempted', reason) for job in self._pending]
            self._pending.clear()
            running = self._current
            if running is not None:
                running.cancel = reason
            self._cv.notify_all()
        for done in ended:
            self._send_outcome(done)
        with self._cv:
            return self._cv.wait_for(lambda: running is None or running.finished, timeout)

    def status(self):
        """{'running': id of the running instruction or None, 'waiting': instructions queued}."""
        with self._cv:
            return {'running': self._current.id if self._current else None,
                    'waiting': len(self._pending)}

    def close(self, timeout=10.0):
        """Stop the worker; a running instruction ends without an outcome."""
        with self._cv:
            self._closing = True
            self._cv.notify_all()
        self._thread.join(timeout)

    # -- the worker --------------------------------------------------------------------------
    def _work(self):
        while True:
            with self._cv:
                while not self._pending and not self._closing:
                    self._cv.wait()
                if self._closing:
                    return
                job = self._current = self._pending.popleft()
            try:
                done = self._run(job)
            except Exception as e:   # a bug must not wedge the node: report it and go on
                self._log(f'instruction {job.id} failed: {type(e).__name__}: {e}')
                done = outcome(job, 'rejected', f'internal error: {type(e).__name__}: {e}')
            with self._cv:
                self._current = None
            if not self._closing:
                self._send_outcome(done)
            with self._cv:
                job.finished = True
                self._cv.notify_all()

    def _run(self, job):
        """Follow ``job`` to its end; return its outcome."""
        sentences = [self.language.tokenize(t) for t in job.sentences]
        run = Run(job, sentences, views=[] if self.settings.attention else None)
        try:
            observation, run.resets = self._wait(job, self._is_current(job))
            run.saw(observation)
            status, reason = (self._greedy if self.settings.decode == 'greedy' else self._beam)(
                run, observation)
        except Interrupted as e:
            status, reason = e.status, e.reason
        except WorldError as e:
            status, reason = 'rejected', f'cannot plan: {e}'
        done = outcome(job, status, reason, run)
        if self.settings.attention:
            done['attention'] = self._attention(run)
        return done

    def _attention(self, run):
        """Per finished sentence: its words, its decisions and each decision's weights over the words.

        The decoder is replayed on the views the sentence's decisions were taken on (``Policy.trace``).
        """
        out, first = [], 0
        for words, end in zip(run.sentences, run.ends):
            moves = run.actions[first:end]
            decisions = moves + (['stop'] if len(moves) < self.settings.max_steps else [])
            _, weights = self.policy.trace(words, run.views[first:first + len(decisions)])
            out.append({'words': words, 'actions': decisions,
                        'weights': [[round(w, 4) for w in row] for row in weights.tolist()]})
            first = end
        return out

    def _greedy(self, run, observation):
        capped = []
        for i, tokens in enumerate(run.sentences):
            follower = SentenceFollower(self.policy, tokens, self.settings.max_steps)
            while (action := follower.decide(observation['view'])) not in ('stop', None):
                observation = self._move(run, action)
            run.ends.append(len(run.actions))
            if action is None:
                capped.append(i)
        return self._finish(run, capped)

    def _beam(self, run, observation):
        s = self.settings
        world = self._world(s.world or observation['world'])
        caps = [s.max_steps] * len(run.sentences)   # moves left per sentence
        first = 0
        while first < len(run.sentences):
            pose = world.check_pose(pose_of(observation))   # WorldError if the copy lacks it
            segments = beam_search.plan(self.policy, world, pose, run.sentences[first:], s.beam_width,
                            caps[first:])
            first, observation = self._execute(run, segments, first, caps, observation)
        return self._finish(run, [i for i, left in enumerate(caps) if left == 0])

    def _execute(self, run, segments, first, caps, observation):
        """Execute planned segments (sentences ``first``...) while the sim does what was predicted.

        Return (the sentence to replan from, its observation); past the last one if all went to plan.
        """
        for i, (actions, poses) in enumerate(segments, first):
            self._send_plan(poses)
            for action, predicted in zip(actions, poses[1:]):
                observation = self._move(run, action)
                caps[i] -= 1
                if pose_of(observation) != predicted:
                    run.replans += 1
                    return i, observation
            run.ends.append(len(run.actions))
        return len(run.sentences), observation

    def _move(self, run, action):
        """Execute one move; record it and the pose it led to; return its observation."""
        observation = self._act(run, action)
        run.saw(observation, action)
        return observation

    def _finish(self, run, capped):
        """Send the final ``stop`` unless the last sentence ran out of moves; return the status."""
        n = len(run.sentences)
        if capped:
            which = ', '.join(str(i + 1) for i in capped)
            status, reason = 'max_steps', (f'sentence {which} of {n} reached max_steps '
                                           f'({self.settings.max_steps}) without stopping')
        else:
            status, reason = 'stopped', f'stopped after {count(len(run.actions), "action")} ' \
                                        f'({count(n, "sentence")})'
        if not capped or capped[-1] != n - 1:
            run.seq = self._act(run, 'stop')['seq']
        unknown = sorted({t for s in run.sentences for t in s if t not in self.policy.vocab.index})
        if unknown:
            shown = ', '.join(repr(w) for w in unknown[:SHOW_UNKNOWN])
            more = ', ...' if len(unknown) > SHOW_UNKNOWN else ''
            reason += f'; {count(len(unknown), "word")} unknown to the model: {shown}{more}'
        reason += self._language_hint(run.sentences)
        return status, reason

    def _language_hint(self, sentences):
        """'; the model expects Mandarin ...' when most words (occurrences) are unknown to it."""
        words = [t for s in sentences for t in s]
        unknown = sum(t not in self.policy.vocab.index for t in words)
        if 2 * unknown <= len(words):
            return ''
        lang = self.language
        return (f'; most words are unknown: the model expects {lang.name} instructions '
                f'(lang {lang.code})')

    def _world(self, name):
        if name not in self._worlds:
            self._worlds[name] = load_world(name)
        return self._worlds[name]

    # -- lock-step with the sim --------------------------------------------------------------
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
        timeout = self.settings.observation_timeout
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
