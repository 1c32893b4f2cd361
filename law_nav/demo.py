"""``law-nav demo``: the sim and the planner as two processes over DDS, following one instruction.

Prints each action and the observation that answers it as they happen, then the outcome (with
--json, the outcome as one JSON object on the last line). Both processes are stopped before it exits.
"""
import argparse
import json
import os
import signal

from law_nav import corpus
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter
from law_nav.ros.planner_client import planner_client
from law_nav.ros.processes import PLANNER, SIM, STARTUP, Child, interrupt, isolate, sim_params
from law_nav_sim.interface import DEFAULT_START
from law_nav_sim.world import CORPUS_WORLDS, WorldError, load_world

DEMO_INSTRUCTION = 'turn right and go forward to the hatrack. turn left and walk to the bar stool'
DEMO_INSTRUCTIONS = {'en': DEMO_INSTRUCTION,   # the same route in each language a model may expect
                     'zh': '右转并往前走到帽架处。左转走到凳子处'}
HEADING = {0: 'north', 90: 'east', 180: 'south', 270: 'west'}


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
    return f'({pose["x"]}, {pose["y"]}) facing {HEADING.get(pose["heading"], pose["heading"])}'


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
        for child in children:
            child.stop()


def main(argv=None, prog='law-nav demo'):
    """Run the demo; exit status 0 if the planner stopped (or ran out of steps), else 1."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--world', default='demo',
                        help='demo (default), grid, jelly, l (SAIL corpus) or a map file')
    parser.add_argument('--start', type=int, nargs=3, metavar=('X', 'Y', 'HEADING'),
                        help='start pose (default: the world\'s demo start)')
    parser.add_argument('--instruction', help=f'the text to follow (default on the demo world: '
                                              f'"{DEMO_INSTRUCTION}")')
    parser.add_argument('--model', help='model folder (default: the shipped models/default); with a '
                                        'Mandarin model (law-nav train --lang zh) the default '
                                        f'instruction is "{DEMO_INSTRUCTIONS["zh"]}"')
    parser.add_argument('--decode', choices=('greedy', 'beam'), default='greedy', help='planner decoding')
    parser.add_argument('--json', action='store_true',
                        help='print the outcome as one JSON object on the last line')
    args = parser.parse_args(argv)
    try:
        world, start, text = scenario(args.world, args.start, args.instruction, model_lang(args.model))
    except WorldError as e:
        parser.exit(1, f'{prog}: {e}\n')
    isolate()
    print(f'{prog}: world {world}, start {describe(dict(zip(("x", "y", "heading"), start)))}, '
          f'ROS_DOMAIN_ID {os.environ["ROS_DOMAIN_ID"]}; starting the sim and the planner',
          flush=True)
    params = [f'decode:={args.decode}'] + ([f'model:={args.model}'] if args.model else [])
    signal.signal(signal.SIGTERM, interrupt)   # stop the children on SIGTERM too
    try:
        outcome = run(world, start, text, params)
    except (RuntimeError, TimeoutError) as e:
        parser.exit(1, f'{prog}: {e}\n')
    except KeyboardInterrupt:
        return 130
    final = describe(outcome['final_pose']) if outcome['final_pose'] else 'none'
    print(f'outcome: {outcome["status"]}: {outcome["reason"]}; actions '
          f'{" ".join(outcome["actions"]) or "(none)"}; final pose {final}', flush=True)
    if args.json:
        print(json.dumps(outcome), flush=True)
    return 0 if outcome['status'] in ('stopped', 'max_steps') else 1
