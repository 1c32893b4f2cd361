"""``law-nav demo``: the sim and the planner as two processes over DDS, following one instruction.

Prints each action and the observation that answers it as they happen, then the outcome (with
--json, the outcome as one JSON object on the last line). Both processes are stopped before it exits.
"""

from law_nav import corpus
from law_nav.model_files import ModelError
from law_nav.ros.planner_client import planner_client
from law_nav.ros.processes import PLANNER, SIM, STARTUP, Child, sim_params, stop_all
from law_nav_sim.interface import DEFAULT_START
from law_nav_sim.world import CORPUS_WORLDS, load_world, say_pose

DEMO_INSTRUCTION = 'turn right and go forward to the hatrack. turn left and walk forward to the stool'
DEMO_INSTRUCTIONS = {'en': DEMO_INSTRUCTION,   # the same route in each language a model may expect
                     'zh': '右转并往前走到帽架处。左转往前走两步到凳子处'}   # ... two steps to the stool


def scenario(world, start, instruction, lang='en'):
    """Fill in the start pose and instruction the user left out; return (world, start, text).

    The demo world has its own; a corpus world takes its first single-sentence example's. The
    default text is in ``lang``, the language of the planner's model.
    """
    if world.lower() in CORPUS_WORLDS:
        example = next(e for e in corpus.load_single(lang=lang) if e.map == world.lower())
        default_start, default_text = list(example.start), example.text
    elif world == 'demo':
        default_start, default_text = DEFAULT_START, DEMO_INSTRUCTIONS[lang]
    else:
        default_start, default_text = [*min(load_world(world).items), 0], DEMO_INSTRUCTIONS[lang]
    return world, list(start or default_start), instruction or default_text


def model_lang(folder):
    """The instruction language of the model folder (None: the shipped default, English).

    A folder that cannot be read counts as English here: the planner reports what is wrong with it.
    """
    if not folder:
        return 'en'
    from law_nav.checkpoint import folder_lang  # torch, only to read a given model's language
    try:
        return folder_lang(folder)
    except ModelError:
        return 'en'


def describe(pose):
    """'(2, 0) facing east' for a pose dict."""
    return say_pose(pose['x'], pose['y'], pose['heading'])


def show_observation(observation):
    """Print one observation as a line, after the action it answers."""
    item, action = observation['view']['item'], observation['last_action']
    print((f'action: {action} -> ' if action else '') + f'observation {observation["seq"]}: '
          f'{describe(observation["pose"])}, {observation["result"]}'
          + (f', at the {item}' if item else ''), flush=True)


def run(world, start, text, planner_params, timeout=STARTUP):
    """Start both processes, follow ``text`` and return its outcome (RuntimeError, TimeoutError)."""
    children = [Child('sim', SIM, sim_params(world, start)), Child('planner', PLANNER, planner_params)]

    def alive():
        for child in children:
            child.check()
        return True

    shown = []   # seq of each observation printed

    def show(observation):
        show_observation(observation)
        shown.append(observation['seq'])

    def done(ident):
        outcome = client.outcomes.get(ident)
        return outcome is not None and (outcome['final_seq'] or 0) <= max(shown)

    try:
        with planner_client('law_nav_demo', on_observation=show) as client:
            client.spin_until(lambda: alive() and shown and client.planner_ready(),
                              'sim and planner', timeout)
            print(f'instruction: {text}', flush=True)
            ident = client.send(text, 'demo')
            client.spin_until(lambda: alive() and done(ident), 'outcome', timeout)   # all printed
            return client.outcomes[ident]
    finally:
        stop_all(children)
