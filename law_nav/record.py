"""``law-nav record``: run the evaluation through the real node graph and record it into a bag.

The sim and the planner run as separate processes; each test map is followed by a planner on the
models that never saw it (``DIR/<map>``, as ``law-nav evaluate`` decodes it). For each example, in
``law-nav evaluate``'s order, this process publishes the example on ``/episode``, resets the sim to
its world and start pose, sends its sentences on ``/instruction`` and waits for the ``/outcome``.
A recorder in this process writes every message on the recorded topics (law_nav's, and the RViz
ones, so that the bag replays into RViz) into the bag. The next example starts only once the
outcome is in it, with the poses the sim sent with each observation; a planner's first example
waits until the sim's latched messages and both nodes' ``/diagnostics`` are in it too.
``law-nav score BAG`` scores the bag.

Faults lose nothing already done: on Ctrl-C, SIGTERM, a planner or sim that dies, or an
instruction that times out, the open storage file is finished and the run says what failed;
``--resume`` continues the bag with the examples it lacks. Layout: ``msg_docs/bag.md``.
"""
import json
import signal
import subprocess
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from law_nav import corpus, folds, progress, score, wire
from law_nav.bag import BagError, BagWriter
from law_nav.model_files import ModelError
from law_nav.ros.planner_client import PlannerClient, planner_client
from law_nav.ros.processes import PLANNER, SIM, Child, command, isolate, sim_params
from law_nav.ros.recorder_node import Recorder
from law_nav_sim.client import TIMEOUT
from law_nav_sim.episode import pose_dict
from law_nav_sim.interface import EPISODE, PLANNER_NODE, SIM_NODE, publisher

STARTUP = 180.0    # seconds for the sim or a planner to come up (torch on a busy machine)
SETTLE = 5.0       # seconds an example waits, at most, for the poses sent with its observations
ANSWER = 120.0     # seconds for any single answer once running (the planner reports its own timeouts;
                   # a multi-sentence outcome took over 60 s on 2 cores shared with a training)
METADATA_KEY = 'law_nav.record'   # the run's settings (CONFIG) as JSON, in metadata.yaml's custom_data
CONFIG = ('task', 'models', 'decode', 'beam', 'paragraph_start', 'lang', 'heading', 'reorient', 'speaker',
          'speaker_weight')   # a resumed run shares these
WITH_OBSERVATION = ('/pose', '/robot_pose', '/path')   # the sim publishes one of each with every
#                                                        /observation, just after it (SimNode._publish)
LATCHED_AT_START = ('/observation', '/map_markers', *WITH_OBSERVATION)   # the sim's, at start-up
DEFAULTS = {'lang': 'en', 'heading': 'convention', 'reorient': 'off'}   # what episodes recorded
                                                                         # before a key existed meant


def test_set(task, maps, limit, lang='en', heading='convention'):
    """[(example, sentence texts)]: ``law-nav evaluate``'s examples, in its order (texts in ``lang``).

    ``heading``: where an unknown start heading starts (``folds.examples_of``).
    """
    single = {e.id: e for e in corpus.load_single(lang=lang)}
    split = corpus.language(lang).split_sentences    # a paragraph without sentences: as evaluate cuts it
    return [(e, [e.text] if task == 'single' else [single[i].text for i in e.sentence_ids] or
             split(e.text) or [e.text])
            for name in maps for e, _ in folds.examples_of(task, name, heading=heading, lang=lang)[:limit]]


def planner_params(args, name):
    """The planner's parameters for test map ``name``: ``law-nav evaluate``'s decoding options."""
    params = [f'decode:={args.decode}', f'beam_width:={args.beam}']
    if args.decode == 'beam':
        speaker = folds.fold_folder(args.speaker, name, 'speaker-*.pt') if args.speaker else 'none'
        params += [f'speaker:={speaker}', f'speaker_weight:={args.speaker_weight}']
    return params


def episode_message(example, texts, config, ident, index, total):
    """The ``/episode`` message of one example (msg_docs/episode.md)."""
    return wire.episode(config, example.id, example.map, pose_dict(example.start),
                        pose_dict(example.goal), texts, example.sentence_ids or [example.id], ident,
                        str(folds.fold_folder(config['models'], example.map)), index, total)


def text(raw):
    """The data of a serialized std_msgs/String."""
    return deserialize_message(raw, String).data


def data(raw):
    """The JSON payload of a serialized std_msgs/String."""
    return json.loads(text(raw))


class Tape:
    """What the recorder has written so far, as far as the run needs to know it."""

    def __init__(self, recorder):
        """Follow the recorded ``/episode``, ``/observation``, ``/action``, ``/outcome``, ``/diagnostics``."""
        self.episodes, self.outcomes, self.observation, self.stops = set(), {}, {}, 0
        self.reports = {}   # node name: the values of its latest recorded /diagnostics status
        self.written = recorder.written
        recorder.listen('/diagnostics', self._on_diagnostics)
        recorder.listen('/action', lambda raw: setattr(self, 'stops', self.stops + (text(raw) == 'stop')))
        recorder.listen('/episode', lambda raw: self.episodes.add(data(raw)['instruction_id']))
        recorder.listen('/outcome', lambda raw: self.outcomes.setdefault((o := data(raw))['id'], o))
        recorder.listen('/observation', lambda raw: setattr(self, 'observation', data(raw)))

    def _on_diagnostics(self, raw):
        for status in deserialize_message(raw, DiagnosticArray).status:
            self.reports[status.name] = {v.key: v.value for v in status.values}

    def reported(self, model):
        """Whether ``/diagnostics`` statuses of the sim and of a new planner on ``model`` are recorded.

        New: it has served no instruction yet, so it is not a planner before it on the same folder.
        """
        planner = self.reports.get(PLANNER_NODE, {})
        return SIM_NODE in self.reports and (planner.get('model'), planner.get('instructions_served')) == \
            (model, '0')

    def posed(self):
        """Whether an observation is recorded and, for each one, what the sim sends with it.

        Those topics keep one message: under load one can be replaced before the recorder takes it.
        """
        observations = self.written['/observation']
        return observations > 0 and all(self.written[t] == observations for t in WITH_OBSERVATION)

    def stopped(self, episode, stops):
        """Whether a ``stop`` after the first ``stops`` and the sim's end of ``episode`` are recorded."""
        return self.stops > stops and (self.observation['episode'], self.observation['result']) == \
            (episode, 'stopped')


class GuardedClient(PlannerClient):
    """A PlannerClient whose every wait fails at once (RuntimeError) when ``guard()`` raises."""

    def __init__(self, name, **kwargs):
        """Create the client's endpoints; ``guard`` is a no-op until set."""
        super().__init__(name, **kwargs)
        self.guard = lambda: None

    def spin_until(self, done, what, timeout=TIMEOUT):
        """Process callbacks until ``done()``, checking ``guard()`` first each time."""
        def check():
            self.guard()
            return done()
        super().spin_until(check, what, timeout)


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived: the run ends at the next step."""


class Session:
    """The sim, one planner at a time, and this process's client node with its recorder."""

    def __init__(self, client, writer, models, signals, planner_params):
        """Start recording on ``client`` (a GuardedClient); no process is started yet.

        ``signals`` is the list ``deferred_signals`` appends to; ``planner_params(name)`` gives the
        planner of test map ``name`` its parameters.
        """
        self.client, self.models, self.planner_params = client, models, planner_params
        self.signals = signals
        self.recorder = Recorder(client, writer)
        self.tape = Tape(self.recorder)
        self.episode_pub = publisher(client, String, EPISODE)
        self.sim = self.planner = self.map = None
        client.guard = self.check

    def children(self):
        """The running child processes."""
        return [c for c in (self.sim, self.planner) if c is not None]

    def check(self):
        """Raise Interrupted after a signal, RuntimeError (with its output) if a child has exited."""
        if self.signals:
            raise Interrupted(f'interrupted by {signal.Signals(self.signals[0]).name}')
        for child in self.children():
            child.check()

    def wait(self, done, what, timeout=ANSWER):
        """Spin until ``done()``; raise RuntimeError at once if a child process has exited."""
        self.client.spin_until(done, what, timeout)

    def settle(self, done, timeout=SETTLE):
        """Spin until ``done()`` or for ``timeout`` seconds, whichever comes first."""
        try:
            self.client.spin_until(done, 'the bag settled', timeout)
        except TimeoutError:
            pass

    def use_map(self, name, start):
        """Make the sim run world ``name`` and a planner on ``DIR/name`` follow instructions."""
        if self.sim is None:
            self.sim = Child('sim', SIM,
                             sim_params(name, start))
        elif self.map != name:
            [result] = self.client.set_parameters(ANSWER, world=name)
            if not result.successful:
                raise RuntimeError(f'the sim refused world {name}: {result.reason}')
        if self.map != name:
            if self.planner is not None:
                self.planner.stop()
            folder = folds.fold_folder(self.models, name)
            self.planner = Child('planner', PLANNER,
                                 [f'model:={folder}', *self.planner_params(name)])
            self.map = name
            c = self.client
            self.wait(lambda: c.observation is not None and c.action_pub.get_subscription_count() > 0
                      and c.instruction_pub.get_subscription_count() > 0
                      and c.outcome_sub.get_publisher_count() > 0 and self.recorder.matched()
                      and all(self.tape.written[t] for t in LATCHED_AT_START)
                      and self.tape.reported(str(folder)),
                      f'the sim and a planner on {folder}, all matched, the sim\'s latched messages and '
                      'both /diagnostics recorded', STARTUP)

    def follow(self, episode, reorient=None):
        """Record one episode (see msg_docs/episode.md) and return its outcome.

        ``reorient`` (True, False or None) goes with the instruction.
        """
        ident = episode['instruction_id']
        self.episode_pub.publish(String(data=json.dumps(episode)))
        self.wait(lambda: ident in self.tape.episodes, f'/episode {ident} recorded')
        seq = self.client.reset_to([episode['start'][k] for k in ('x', 'y', 'heading')], ANSWER)
        self.wait(lambda: self.tape.observation.get('seq', 0) >= seq, f'reset observation {seq} recorded')
        number, stops = self.tape.observation['episode'], self.tape.stops
        self.client.send(episode['sentences'], ident, min_seq=seq, reorient=reorient)
        self.wait(lambda: ident in self.tape.outcomes, f'outcome of {ident}')
        outcome = self.tape.outcomes[ident]
        if outcome['status'] == 'stopped':   # the stop and the sim's end go with the episode in the bag
            self.wait(lambda: self.tape.stopped(number, stops), f'sim episode {number} stopped')
        self.settle(self.tape.posed)   # a pose lost on a depth-1 topic is not waited for
        return outcome

    def close(self):
        """Stop the planner and the sim."""
        for child in self.children():
            child.stop()


def resumable(path, config):
    """Example ids the bag at ``path`` has finished; raise BagError if its runs differ from ``config``."""
    found = score.episodes(path)
    for key in CONFIG:
        theirs = {e.get(key, DEFAULTS.get(key)) for e in found} - {config[key]}
        if theirs:
            raise BagError(f'{path} was recorded with {key} {sorted(map(str, theirs))}, '
                           f'not {config[key]}: resume it with the same settings')
    return set(score.finished(found))


@contextmanager
def deferred_signals():
    """Make SIGINT and SIGTERM only note their arrival; yield the list of signals received.

    ``Session.check`` acts on it between steps, so a signal never lands inside a bag write.
    """
    received = []
    old = {s: signal.signal(s, lambda number, _: received.append(number))
           for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


@dataclass
class Tally:
    """How far a run got: episodes finished, and a line for each example that failed."""

    finished: int = 0
    failed: list = field(default_factory=list)


def follow_all(session, todo, config, split, tally):
    """Record every example of ``todo``, counting in ``tally``.

    Under beam decoding each instruction says whether it is reoriented (``folds.reorient_flags``
    of the run's ``reorient``), as ``law-nav evaluate`` decides it.
    """
    run = uuid.uuid4().hex[:8]
    flags = dict(zip([e.id for e, _ in todo], folds.reorient_flags(todo, config['reorient']))) \
        if config['decode'] == 'beam' else {}
    for i, (e, texts) in enumerate(shown := progress.bar(todo, 'recording', unit='episode')):
        session.use_map(e.map, e.start)
        outcome = session.follow(episode_message(e, texts, config, f'{e.id}@{run}', i, len(todo)),
                                 flags.get(e.id))
        if outcome['status'] in wire.FINISHED:
            tally.finished += 1
        else:
            tally.failed.append(f'failed: {e.id}: {outcome["status"]}: {outcome["reason"]}')
        if split and (i + 1) % split == 0:
            session.recorder.writer.split()
        shown.set_postfix_str(f'{e.map} {e.id} {outcome["status"]}')


def checked_language(folders):
    """``checkpoint.check_folders`` (every folder's models load; the first one's language), in a child.

    This process runs no model, so it never imports torch: the files are read by ``python -m
    law_nav.checkpoint``. ModelError says what is wrong (the first folder's problem first).
    """
    done = subprocess.run(command('law_nav.checkpoint') + [str(f) for f in folders],
                          capture_output=True, text=True)
    try:
        answer = json.loads(done.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        raise ModelError(f'checking the models failed (exit status {done.returncode}): '
                         f'{done.stderr.strip()[-500:]}') from None
    if 'error' in answer:
        raise ModelError(answer['error'])
    return answer['lang']


def record(args):
    """Record the run; return (exit status, lines to report).

    The model folders are checked first (ModelError), before anything is started or written.
    """
    lang = checked_language([folds.fold_folder(args.models, name) for name in args.map or corpus.MAPS])
    beam = args.decode == 'beam'
    config = {'task': args.task, 'models': str(args.models), 'decode': args.decode,
              'beam': args.beam if beam else 1,
              'paragraph_start': folds.STARTS[0] if args.task == 'multi' else None,   # as examples_of
              'lang': lang, 'heading': args.start_heading, 'reorient': args.reorient,
              'speaker': str(args.speaker) if beam and args.speaker else None,
              'speaker_weight': str(args.speaker_weight) if beam and args.speaker else None}
    writer = BagWriter(args.bag, args.storage, {METADATA_KEY: json.dumps(config, sort_keys=True)})
    if writer.info and not args.resume:
        raise BagError(f'{args.bag} exists; pass --resume to continue it, or choose another --bag')
    earlier = resumable(args.bag, config) if writer.info else set()
    todo = [(e, t) for e, t in test_set(args.task, args.map or corpus.MAPS, args.limit, config['lang'],
                                        args.start_heading) if e.id not in earlier]
    lines = [f'{len(earlier)} example(s) were finished earlier'] if earlier else []
    lines += [f'ignoring unfinished storage files of a killed recording: {p}' for p in writer.abandoned()]
    status, tally, session = 0, Tally(), None
    isolate()
    with deferred_signals() as received, planner_client('law_nav_record', GuardedClient) as client:
        try:
            session = Session(client, writer, args.models, received, lambda name: planner_params(args, name))
            follow_all(session, todo, config, args.split, tally)
        except (Interrupted, RuntimeError, TimeoutError, ValueError) as e:
            status = 128 + received[0] if isinstance(e, Interrupted) else 1
            tally.failed.insert(0, f'stopped early ({e}); an episode in flight was not finished')
        finally:
            if session is not None:
                session.close()
            writer.close()
    lines += [f'recorded {tally.finished} finished episode(s) into {args.bag}'] + tally.failed
    if left := len(todo) - tally.finished:
        lines.append(f'{left} example(s) not finished: run the same command with --resume to finish them')
    return status or (1 if left else 0), lines
