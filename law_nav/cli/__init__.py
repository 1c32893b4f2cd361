"""The ``law-nav`` command line: ``law-nav <command> [options]``, one thin module per command.

A command's module (``law_nav.cli.<command>``) parses the options and calls library code; no
module imports a command's module. A world, corpus or model problem that a command does not handle
itself is one line on stderr (``law-nav <command>: reason``) and exit status 1, not a traceback.
"""
import importlib
import os
import sys

from law_nav.model_files import ModelError
from law_nav_sim.entry import is_ros, missing_ros
from law_nav_sim.world import WorldError

COMMANDS = {
    'replay': ('law_nav.cli.replay', 'replay every gold action sequence on its map'),
    'demo': ('law_nav.cli.demo', 'the sim and the planner over DDS, following one instruction'),
    'bench-planner': ('law_nav.cli.bench_planner', "time the planner's steps and closed loop over DDS"),
    'train': ('law_nav.cli.train', 'train an ensemble on one fold, or several folds and seeds at once'),
    'train-speaker': ('law_nav.cli.train_speaker',
                      'train a speaker P(words | route) on one fold (reranking)'),
    'augment': ('law_nav.cli.augment',
                'synthetic training instructions: sampled routes described by a speaker'),
    'grid': ('law_nav.cli.grid', 'a grid of train, train-speaker and evaluate jobs as Ray tasks (resumable)'),
    'evaluate': ('law_nav.cli.evaluate', 'decode a test set with trained models and score it'),
    'report': ('law_nav.cli.report', 'regenerate docs/RESULTS.md from the shipped models'),
    'bench': ('law_nav.cli.bench', 'time training and decoding'),
    'record': ('law_nav.cli.record', 'run the evaluation through the node graph into a rosbag2 bag'),
    'score': ('law_nav.cli.score', 'score a recorded bag exactly as evaluate scores'),
    'soak': ('law_nav.cli.soak',
             'soak, burst and fault runs through the real processes; docs/RELIABILITY.md'),
    'draw': ('law_nav.cli.draw', 'draw a world and routes (an example, an instruction, a bag) as PNG'),
    'explain': ('law_nav.cli.explain', 'draw the route and the attention heat maps of an instruction'),
    'up': ('law_nav.cli.up', 'start the sim and the planner and keep them running (the launch file)'),
    'corpus': ('law_nav.cli.corpus', 'check that the SAIL corpus is complete: law-nav corpus check'),
}


def usage():
    """Return the top-level help text."""
    lines = ['usage: law-nav <command> [options]', '', 'commands:']
    width = max(map(len, COMMANDS))
    lines += [f'  {name:<{width}}  {about}' for name, (_, about) in COMMANDS.items()]
    return '\n'.join(lines + ['', "run 'law-nav <command> --help' for a command's options"])


def main(argv=None):
    """Run a command; return its exit status. A reader of stdout that left (``| head``) ends it quietly."""
    try:
        return dispatch(sys.argv[1:] if argv is None else argv)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())   # no second error at exit
        return 1


def dispatch(argv):
    """Dispatch to the command's module; return its exit status."""
    if not argv or argv[0] in ('-h', '--help') or argv[0] not in COMMANDS:
        print(usage(), file=sys.stdout if argv and argv[0] in ('-h', '--help') else sys.stderr)
        return 0 if argv and argv[0] in ('-h', '--help') else 2
    prog = f'law-nav {argv[0]}'
    try:
        module = importlib.import_module(COMMANDS[argv[0]][0])
    except ModuleNotFoundError as e:   # a command that runs nodes, without ROS 2 installed
        if not is_ros(e.name):
            raise
        print(missing_ros(prog, e), file=sys.stderr)
        return 1
    try:
        return module.main(argv[1:], prog=prog) or 0
    except (WorldError, ModelError) as e:   # bad input, e.g. no corpus at LAW_NAV_DATA
        print(f'{prog}: {e}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
