"""``law-nav demo``: the options; the work is ``law_nav.demo``."""
import argparse
import json
import os

from law_nav import demo as library
from law_nav.demo import DEMO_INSTRUCTION, DEMO_INSTRUCTIONS, describe, model_lang, run, scenario
from law_nav.model_files import member_files
from law_nav.options import HelpFormatter
from law_nav.ros.processes import interrupt_on_signals, isolate
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav demo'):
    """Run the demo; exit status 0 if the planner stopped (or ran out of steps), else 1."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__, formatter_class=HelpFormatter)
    parser.add_argument('--world', default='demo',
                        help='demo (default), grid, jelly, l (SAIL corpus) or a map file')
    parser.add_argument('--start', type=int, nargs=3, metavar=('X', 'Y', 'HEADING'),
                        help='start pose (default: the world\'s demo start)')
    parser.add_argument('--instruction', help=f'the text to follow (default on the demo world: '
                                              f'"{DEMO_INSTRUCTION}")')
    parser.add_argument('--model', help='model folder (default: the shipped models/default); with a '
                                        'Mandarin model (law-nav train --lang zh) the default '
                                        f'instruction is "{DEMO_INSTRUCTIONS["zh"]}"')
    parser.add_argument('--decode', choices=('beam', 'greedy'), default='beam',
                        help="planner decoding (default: beam, the planner's own default)")
    parser.add_argument('--json', action='store_true',
                        help='print the outcome as one JSON object on the last line')
    args = parser.parse_args(argv)
    if args.model:
        member_files(args.model)   # a bad folder is refused before any node starts (ModelError)
    try:
        world, start, text = scenario(args.world, args.start, args.instruction, model_lang(args.model))
    except WorldError as e:
        parser.exit(1, f'{prog}: {e}\n')
    isolate()
    print(f'{prog}: world {world}, start {describe(dict(zip(("x", "y", "heading"), start)))}, '
          f'ROS_DOMAIN_ID {os.environ["ROS_DOMAIN_ID"]}; starting the sim and the planner',
          flush=True)
    params = [f'decode:={args.decode}'] + ([f'model:={args.model}'] if args.model else [])
    interrupt_on_signals()   # stop the children on Ctrl-C and SIGTERM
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
