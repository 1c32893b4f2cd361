"""``law-nav bench-planner``: the options; the work is ``law_nav.bench_planner``."""
import argparse
import json
import time
from pathlib import Path

import torch

from law_nav import bench_planner as library
from law_nav.bench_planner import bench
from law_nav.options import HelpFormatter
from law_nav.ros.planner_node import PlannerNode, default_model
from law_nav.ros.processes import STARTUP
from law_nav_sim.world import CORPUS_WORLDS


def main(argv=None, prog='law-nav bench-planner'):
    """Print the benchmark (text, or one JSON object with --json)."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('--model', default=default_model(),
                        help='model folder (default: models/default)')
    parser.add_argument('--speaker', default='',
                        help="the planner's speaker parameter for the reranked configuration ('': the "
                             "default speaker, if it fits the model)")
    parser.add_argument('--world', default='l', choices=sorted(CORPUS_WORLDS),
                        help='corpus map whose sentences are followed (default: l)')
    parser.add_argument('-n', type=int, default=100, help='instructions (default 100)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the sample of sentences')
    parser.add_argument('--processes', type=int, default=0, metavar='N',
                        help='also start the sim and planner as processes: start-up times, then their '
                             'resident memory after N instructions (default 0: skip)')
    parser.add_argument('--startup-timeout', type=float, default=STARTUP, metavar='S',
                        help=f'--processes: seconds each process gets to come up (default {STARTUP:g}; '
                             'importing torch on a loaded machine can take minutes)')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--out', help="also store the report under 'planner' in this JSON file "
                                      '(other keys kept, e.g. docs/bench.json; default: none)')
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    report = bench(PlannerNode, args.model, args.world, args.n, args.seed, args.processes,
                   args.startup_timeout, args.speaker)
    report['date'] = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    if args.out:
        path = Path(args.out)
        stored = json.loads(path.read_text()) if path.exists() else {}
        path.write_text(json.dumps({**stored, 'planner': report}, indent=1) + '\n')
    if args.json:
        print(json.dumps(report))
        return 0
    lat, step = report['step_latency'], report['model_step']
    print(f'{report["instructions"]} instructions ({report["actions"]} actions) on {report["world"]}, '
          f'model {report["model"]} ({report["members"]} members)')
    for what, t in (('step latency (observation received -> action published)', lat),
                    ('model step (Policy.step) in the same run', step)):
        print(f'{what:<56} median {t["median_ms"]:.2f} ms, p99 {t["p99_ms"]:.2f} ms over {t["n"]} steps')
    print(f'closed loop: {report["closed_loop_per_s"]:.1f} instructions/s '
          f'({report["closed_loop_with_resets_per_s"]:.1f}/s with the sim resets); offline greedy: '
          f'{report["offline_greedy_per_s"]:.1f}/s; same actions: {report["same_actions_as_offline"]}')
    print(f'reference step (bare LSTMCell(178, 100), batch 1): {report["reference_step_ms"]:.3f} ms; '
          + ', '.join(f'{k} {v:.2f}' for k, v in report['ratios'].items()))
    for name, t in report['first_action'].items():
        unspoken = ' (no speaker fits the model)' if 'speaker' in name and not t['speaker'] else ''
        print(f'instruction -> first action, {name}{unspoken}: '
              f'median {t["median_ms"]:.1f} ms, p99 {t["p99_ms"]:.1f} ms over {t["n"]} sentences '
              f'(p99 {t["p99_reference_steps"]:.0f} reference steps)')
    for key in ('processes', 'start_up_costs'):
        if key in report:
            print(f'{key}: {json.dumps(report[key])}')
    return 0
