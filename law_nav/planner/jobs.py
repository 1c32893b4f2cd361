"""One instruction as the planner holds it (``Job``), what its run did (``Run``), and its outcome."""
from dataclasses import dataclass, field

from law_nav import wire
from law_nav.corpus import split_sentences
from law_nav_sim.world import Pose

QUOTE = 200          # characters of an over-long instruction echoed back in its outcome


@dataclass(eq=False)   # each instruction is itself: two with the same fields are not one
class Job:
    """One instruction: its id, text and sentences, and the observation seq it must start from.

    ``settings`` and ``reranker`` are the planner's when it arrived: its run keeps them. ``watch``,
    if given, follows it: ``watch.step(action, pose, sentence)`` after each move (``Run.sentence``),
    ``watch.ended(outcome)`` once its outcome is sent.
    """

    id: str
    text: str
    sentences: list
    min_seq: int = 0
    reorient: bool = None   # the instruction's own "reorient", or None: the planner's parameter decides
    cancel: str = ''        # set when preempted: the reason
    finished: bool = False  # set once its outcome is sent
    settings: object = None   # settings.Settings
    reranker: object = None   # decoding.Rerank, or None: the beam's best route
    watch: object = None      # e.g. the action goal it serves


@dataclass
class Run:
    """What one instruction has done so far."""

    job: Job
    sentences: list
    resets: int = 0                              # the planner's reset count when it started
    actions: list = field(default_factory=list)
    poses: list = field(default_factory=list)    # dicts, start first
    replans: int = 0
    turns: int = 0                               # free turns of a reoriented start, before sentence 1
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

    def sentence(self):
        """The sentence the latest move belongs to: 0 for the first, -1 for a reoriented start's turns."""
        return -1 if len(self.actions) <= self.turns else len(self.ends)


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
    job.min_seq, job.reorient = found['min_seq'], found['reorient']
    return job, problem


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
