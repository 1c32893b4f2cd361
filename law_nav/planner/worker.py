"""The planner: a queue under a busy policy, a worker thread, and each instruction followed.

Greedy decoding decides each step from the live observation (``greedy.SentenceFollower``); beam
decoding plans the whole instruction on a copy of the world exactly as ``law-nav evaluate`` decodes
(``decoding.routes``: the beam search, the free turns of a reoriented start, the speaker's choice),
executes the plan and replans the rest where the sim did something else. The waiting is
``law_nav.planner.lockstep``'s. Settings may change while it runs (``Planner.change``): each
instruction keeps the settings (and the reranker) in force when it arrived.
"""
import itertools
import threading
from collections import deque

from law_nav import decoding
from law_nav.corpus import language
from law_nav.greedy import SentenceFollower
from law_nav.planner.jobs import Interrupted, Run, count, outcome, parse_instruction, pose_of
from law_nav.planner.lockstep import LockStep
from law_nav.wire import AUTO_ID
from law_nav_sim.world import WorldError, load_world

SHOW_UNKNOWN = 5     # unknown words named in a reason


def loaded_worlds(settings):
    """The world ``settings`` name, loaded: {name: World}, {} for ''; ValueError if they are bad."""
    if wrong := settings.problems():
        raise ValueError('; '.join(wrong))
    return {settings.world: load_world(settings.world)} if settings.world else {}


class Planner(LockStep):
    """Instructions in, actions out, in lock-step with the sim's observations.

    ``send_action(word)`` publishes one action; ``send_outcome(dict)`` publishes one outcome;
    ``can_send()`` tells whether the sim listens to actions yet (an action sent before it does is
    lost); ``log(text)`` reports internal errors; ``send_plan(poses)``, if given, gets the planned
    poses of each sentence as beam decoding starts executing it; ``reranker`` (``decoding.Rerank``),
    if given, lets a speaker choose among beam decoding's final routes. Feed it with ``observe``
    and ``instruct`` from any thread, ``change`` the settings and ``cancel`` an instruction from any
    thread; ``close`` stops the worker.
    """

    def __init__(self, policy, settings, send_action, send_outcome, can_send=lambda: True,
                 log=print, send_plan=None, reranker=None, ids=None):
        """Check the settings and the ``world`` they name (ValueError); start the worker thread."""
        self._worlds = loaded_worlds(settings)   # the worlds beam decoding plans on, by name
        super().__init__(send_action, can_send, log)
        self.policy, self.settings, self.reranker = policy, settings, reranker
        self.language = language(policy.lang)   # how its instructions are read
        self._send_outcome = send_outcome
        self._send_plan = send_plan or (lambda poses: None)
        self._pending = deque()  # jobs waiting (the first is next)
        self._current = None     # the job running
        self._ids = ids or itertools.count(1)   # numbers of automatic ids (the node's: its life long)
        self._thread = threading.Thread(target=self._work, name='planner', daemon=True)
        self._thread.start()

    # -- instructions ------------------------------------------------------------------------
    def instruct(self, data, watch=None):
        """Take the data of one /instruction message: run, queue, preempt or reject it.

        ``watch``, if given, follows the instruction (``jobs.Job``). Return its id.
        """
        with self._cv:
            job, problem = self._parse(data, watch)
            ended = []
            if not problem:
                problem = self._admit(job, ended)
            if problem:
                ended.append((job, outcome(job, 'rejected', problem, max_chars=job.settings.max_chars)))
            self._cv.notify_all()
        for other, done in ended:
            self._end(other, done)
        return job.id

    def _end(self, job, done):
        """Send the outcome ``done`` of ``job``, then tell its watch."""
        self._send_outcome(done)
        if job.watch is not None:
            job.watch.ended(done)

    def _admit(self, job, ended):
        """Queue ``job`` under the busy policy; return why it is rejected, or ''."""
        s = job.settings
        if len(job.text) > s.max_chars:
            return f'instruction too long: {len(job.text)} characters (max_chars {s.max_chars})'
        if not any(self.language.tokenize(t) for t in job.sentences):
            return 'no words to follow: the instruction is empty, blank or has no letters or digits'
        if job.reorient and s.decode == 'greedy':
            return '"reorient": true needs decode beam (greedy decides each step as the robot faces)'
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
                ended.append((other, outcome(other, 'preempted', other.cancel)))
        self._pending.append(job)
        return ''

    def _parse(self, data, watch=None):
        """``parse_instruction`` in the model's language; an automatic id if none; the settings now."""
        job, problem = parse_instruction(data, self.language.split_sentences)
        if job.id is None:
            job.id = f'{AUTO_ID}{next(self._ids)}'
        job.settings, job.reranker, job.watch = self.settings, self.reranker, watch
        return job, problem

    def reject(self, data, reason, watch=None):
        """Answer the data of one /instruction message with a ``rejected`` outcome; return its id."""
        with self._cv:
            job, _ = self._parse(data, watch)
        self._end(job, outcome(job, 'rejected', reason, max_chars=job.settings.max_chars))
        return job.id

    def cancel(self, watch, reason):
        """End the instruction ``watch`` follows ``preempted`` for ``reason`` (nothing if it ended).

        A queued one ends at once; a running one at its next step, as when a newer one preempts it.
        """
        with self._cv:
            queued = next((job for job in self._pending if job.watch is watch), None)
            if queued is not None:
                self._pending.remove(queued)
            elif self._current is not None and self._current.watch is watch:
                self._current.cancel = reason
            self._cv.notify_all()
        if queued is not None:
            self._end(queued, outcome(queued, 'preempted', reason))

    def change(self, settings, reranker=None):
        """Take ``settings`` and ``reranker`` for the instructions that arrive from now on.

        ValueError if the settings or the ``world`` they name are bad (nothing changes then).
        """
        worlds = loaded_worlds(settings)
        with self._cv:
            self._worlds.update(worlds)
            self.settings, self.reranker = settings, reranker

    def preempt_all(self, reason, timeout=10.0):
        """End the running and every waiting instruction ``preempted`` for ``reason``.

        Wait until their outcomes are sent (at most ``timeout`` seconds); return whether they were.
        """
        with self._cv:
            ended = [(job, outcome(job, 'preempted', reason)) for job in self._pending]
            self._pending.clear()
            running = self._current
            if running is not None:
                running.cancel = reason
            self._cv.notify_all()
        for job, done in ended:
            self._end(job, done)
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
                self._end(job, done)
            with self._cv:
                job.finished = True
                self._cv.notify_all()

    def _run(self, job):
        """Follow ``job`` to its end; return its outcome."""
        s = job.settings
        sentences = [self.language.tokenize(t) for t in job.sentences]
        run = Run(job, sentences, views=[] if s.attention else None)
        try:
            observation, run.resets = self._wait(job, self._is_current(job))
            run.saw(observation)
            status, reason = (self._greedy if s.decode == 'greedy' else self._beam)(run, observation)
        except Interrupted as e:
            status, reason = e.status, e.reason
        except WorldError as e:
            status, reason = 'rejected', f'cannot plan: {e}'
        done = outcome(job, status, reason, run)
        if s.attention:
            done['attention'] = self._attention(run)
        return done

    def _attention(self, run):
        """Per finished sentence: its words, its decisions and each decision's weights over the words.

        The decoder is replayed on the views the sentence's decisions were taken on (``Policy.trace``).
        """
        out, first = [], run.turns
        for words, end in zip(run.sentences, run.ends):
            moves = run.actions[first:end]
            decisions = moves + (['stop'] if len(moves) < run.job.settings.max_steps else [])
            _, weights = self.policy.trace(words, run.views[first:first + len(decisions)])
            out.append({'words': words, 'actions': decisions,
                        'weights': [[round(w, 4) for w in row] for row in weights.tolist()]})
            first = end
        return out

    def _greedy(self, run, observation):
        capped = []
        for i, tokens in enumerate(run.sentences):
            follower = SentenceFollower(self.policy, tokens, run.job.settings.max_steps)
            while (action := follower.decide(observation['view'])) not in ('stop', None):
                observation = self._move(run, action)
            run.ends.append(len(run.actions))
            if action is None:
                capped.append(i)
        return self._finish(run, capped)

    def _beam(self, run, observation):
        s = run.job.settings
        world = self._world(s.world or observation['world'])
        caps = [s.max_steps] * len(run.sentences)   # moves left per sentence
        reorient = s.reorient == 'first' if run.job.reorient is None else run.job.reorient
        first = 0
        while first < len(run.sentences):
            pose = world.check_pose(pose_of(observation))   # WorldError if the copy lacks it
            [chosen] = decoding.routes(self.policy, [(world, pose, run.sentences[first:])], s.beam_width,
                                       [reorient and not run.actions], run.job.reranker,
                                       caps=[caps[first:]])
            if not run.actions:
                run.turns = chosen.starts[0]
            first, observation = self._execute(run, chosen.segments(turns=True), first, caps, observation)
        return self._finish(run, [i for i, left in enumerate(caps) if left == 0])

    def _execute(self, run, segments, first, caps, observation):
        """Execute planned segments (sentences ``first``...) while the sim does what was predicted.

        The free turns of a reoriented start open the first segment and count against no sentence's
        moves. Return (the sentence to replan from, its observation); past the last one if all went
        to plan.
        """
        for i, (actions, poses) in enumerate(segments, first):
            self._send_plan(poses)
            for action, predicted in zip(actions, poses[1:]):
                observation = self._move(run, action)
                caps[i] -= len(run.actions) > run.turns
                if pose_of(observation) != predicted:
                    run.replans += 1
                    return i, observation
            run.ends.append(len(run.actions))
        return len(run.sentences), observation

    def _move(self, run, action):
        """Execute one move; record it and the pose it led to; return its observation."""
        observation = self._act(run, action)
        run.saw(observation, action)
        if run.job.watch is not None:
            run.job.watch.step(action, observation['pose'], run.sentence())
        return observation

    def _finish(self, run, capped):
        """Send the final ``stop`` unless the last sentence ran out of moves; return the status."""
        n = len(run.sentences)
        if capped:
            which = ', '.join(str(i + 1) for i in capped)
            status, reason = 'max_steps', (f'sentence {which} of {n} reached max_steps '
                                           f'({run.job.settings.max_steps}) without stopping')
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
