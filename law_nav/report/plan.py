"""What ``law-nav report`` measures and where the models are: protocols, tasks, settings, folders."""
from law_nav import folds

PROTOCOLS = ('vdev', 'vtest')
TASKS = ('single', 'multi')
SETTINGS = [('greedy', 1), ('beam', 1), ('greedy', None), ('beam', None)]   # (decode, members)
MAIN_START = folds.STARTS[0]   # multi's headline start: the paragraph's own first pose (strict)
OTHER_START = 'sentence'          # multi is also measured from its first sentence's start
MANDARIN = 'zh'             # <models>/<protocol>-zh holds the Mandarin folds
SPEAKER = 'speaker'         # <models>/<model folder>-speaker holds the speakers of those folds
SPEAKER_RUNS = (('single', MAIN_START), ('multi', MAIN_START))   # beam 10, weight chosen on validation
MANDARIN_SETTINGS = [('single', 'greedy', MAIN_START), ('single', 'beam', MAIN_START),
                     ('multi', 'greedy', MAIN_START), ('multi', 'beam', MAIN_START),
                     ('multi', 'beam', OTHER_START)]   # (task, decode, start), whole ensembles
# Start-heading robustness and the planner's segmentation (vDev, whole ensembles, strict multi):
# (task, decode, start heading, segmentation, reranked by the speakers); the last two need vdev-speaker
ROBUSTNESS = [('single', 'greedy', 'all', 'gold', False), ('single', 'beam', 'all', 'gold', False),
              ('multi', 'beam', 'all', 'gold', False), ('multi', 'beam', 'convention', 'planner', False),
              ('single', 'beam', 'all', 'gold', True), ('multi', 'beam', 'all', 'gold', True)]


# The headline: from any start heading, as the planner follows (beam 10, mean of the four start
# headings; reorient 'unknown': searched from all four headings where the start heading is unknown,
# 'off': as the planner's defaults decode): (what, follower folder, speaker folder or None, split,
# reorient, task)
FOUR_HEADINGS = 'vdev-4h'   # <models>/vdev-4h: the vDev folds trained from all four start headings
HEADLINE = [(where, follower, speaker, split, reorient, task)
            for where, follower, speaker, split, reorient in (
                ('held-out map (vDev test maps)', FOUR_HEADINGS, 'vdev-speaker', 'test', 'unknown'),
                ("training maps (vDev folds' validation split)", FOUR_HEADINGS, None, 'validation',
                 'unknown'),
                ("the planner's default model, with the planner's defaults, on its validation split",
                 'default', None, 'validation', 'off'))
            for task in TASKS]

ABLATION_RUNS = (('single', MAIN_START), ('multi', MAIN_START), ('multi', OTHER_START))   # beam 10


def pct(x):
    """A fraction as a percentage with two decimals."""
    return '–' if x is None else f'{100 * x:.2f}'


def model_folder(protocol, lang='en'):
    """The model folder (under --models) of ``protocol`` in language ``lang``: vdev, vdev-zh, ..."""
    return protocol if lang == 'en' else f'{protocol}-{lang}'


def speaker_folder(protocol, lang='en'):
    """The speakers' folder (under --models) of the follower folder ``model_folder(protocol, lang)``."""
    return f'{model_folder(protocol, lang)}-{SPEAKER}'
