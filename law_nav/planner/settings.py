"""The planner's settings: how it decodes and schedules (each one a parameter of the planner node).

They may change while the planner runs: each instruction keeps the settings in force when it arrived.
"""
from dataclasses import dataclass, field, fields

from law_nav.policy import MAX_STEPS

DECODERS = ('greedy', 'beam')
BUSY_POLICIES = ('queue', 'preempt', 'reject')
REORIENTS = ('off', 'first')    # may the robot first turn in place (free in the search)?


def number(text):
    """``text`` as a float, or NaN if it is not a number."""
    try:
        return float(text)
    except ValueError:
        return float('nan')


def setting(default, about, limits=None):
    """A Settings field with its description and, for a number, its (lowest, highest) value.

    The node turns each field into a ROS parameter, its limits into the descriptor's range.
    """
    return field(default=default, metadata={'about': about, 'limits': limits})


@dataclass
class Settings:
    """How the planner decodes and schedules; every field is a parameter of the planner node."""

    decode: str = setting('beam', 'greedy (the live observation decides each step) or beam '
                                    '(plan on a copy of the world as law-nav evaluate decodes, with '
                                    'reorient and the speaker; execute; replan on mismatch)')
    beam_width: int = setting(10, 'hypotheses kept by beam search (decode beam)', (1, 1000))
    reorient: str = setting('off', 'first: before its first move the robot may turn in place to '
                                     'face any heading, those turns free in the search, so the '
                                     'instruction, not the heading it happens to face, decides how '
                                     'it sets off; off: it sets off as it faces. An instruction\'s '
                                     'JSON "reorient" (true or false) overrides it (decode beam; '
                                     'greedy never reorients)')
    speaker_weight: str = setting('auto', "weight w of the speaker's log-probability in the "
                                          "reranking (1 - w) follower + w speaker (decode beam "
                                          "with a speaker): auto, the weights stored with the "
                                          "speaker (one for single sentences, one for paragraphs, "
                                          "chosen on validation), or a number in [0, 1]")
    max_steps: int = setting(MAX_STEPS, 'moves per sentence before giving up on a stop', (1, 1000))
    world: str = setting('', 'world to plan on for decode beam: grid, jelly, l, demo or a map '
                             "file; '' plans on the world named in the sim's observations")
    observation_timeout: float = setting(10.0, 'seconds to wait for the sim: for the observation '
                                               'that answers an action, or for a first one',
                                         (0.1, 86400.0))
    busy_policy: str = setting('queue', 'what an instruction arriving mid-run does: queue (wait '
                                        'its turn), preempt (the running one ends preempted) or '
                                        'reject')
    queue_size: int = setting(10, 'instructions that may wait (busy_policy queue); more are '
                                  'rejected', (0, 1000))
    max_chars: int = setting(10_000, 'longer instructions are rejected', (1, 1_000_000))
    attention: bool = setting(False, "add each decision's attention weights over the words to the "
                                     'outcome (one more model pass per sentence, after the run)')

    def problems(self):
        """Return what is wrong with these settings, as a list of sentences."""
        wrong = []
        if self.decode not in DECODERS:
            wrong.append(f'decode must be one of {", ".join(DECODERS)}, not {self.decode!r}')
        if self.reorient not in REORIENTS:
            wrong.append(f'reorient must be one of {", ".join(REORIENTS)}, not {self.reorient!r}')
        if self.speaker_weight != 'auto' and not 0 <= number(self.speaker_weight) <= 1:
            wrong.append(f"speaker_weight must be auto or a number in [0, 1], not {self.speaker_weight!r}")
        if self.busy_policy not in BUSY_POLICIES:
            wrong.append(f'busy_policy must be one of {", ".join(BUSY_POLICIES)}, '
                         f'not {self.busy_policy!r}')
        for name, (low, high) in self.limits().items():
            if not low <= getattr(self, name) <= high:
                wrong.append(f'{name} must be from {low} to {high}, not {getattr(self, name)}')
        return wrong

    @classmethod
    def descriptions(cls):
        """Return {name: (default, description)} for every setting."""
        return {f.name: (f.default, f.metadata['about']) for f in fields(cls)}

    @classmethod
    def limits(cls):
        """Return {name: (lowest, highest)} for every number setting."""
        return {f.name: f.metadata['limits'] for f in fields(cls) if f.metadata['limits']}
