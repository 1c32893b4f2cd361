"""``law-nav evaluate``: the options; the work is ``law_nav.evaluate``."""
import argparse
import json
import sys

import torch

from law_nav import corpus, rerank
from law_nav import evaluate as library
from law_nav.corpus import MAPS
from law_nav.evaluate import SPLITS, check_split, evaluate
from law_nav.folds import HEADINGS, REORIENTS, SEGMENTATIONS, STARTS
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter, models_and_task, weight
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav evaluate'):
    """Print the scores (one JSON object with --json)."""
    parser = argparse.ArgumentParser(prog=prog, description=library.__doc__,
                                     formatter_class=HelpFormatter)
    models_and_task(parser)
    parser.add_argument('--decode', choices=('greedy', 'beam'), default='greedy', help='decoding')
    parser.add_argument('--beam', type=int, default=10, help='beam width (--decode beam)')
    parser.add_argument('--map', choices=MAPS, action='append',
                        help='only this test map (repeatable; default: all three)')
    parser.add_argument('--limit', type=int, help='only the first N examples of each map (default: all)')
    parser.add_argument('--members', type=int,
                        help='use only the first K members of each ensemble (default: all)')
    parser.add_argument('--start', choices=STARTS, default='paragraph',
                        help="multi: start each paragraph at the first pose of its own path (default, "
                             "the strict protocol) or at its first sentence's start pose")
    parser.add_argument('--start-heading', choices=HEADINGS, default='convention',
                        help='unknown-heading starts: h - 90 (the corpus convention, default), h, '
                             'h + 90, h + 180 for the first known heading h, or all four')
    parser.add_argument('--reorient', choices=REORIENTS, default='off',
                        help='beam: search the instructions whose start heading is unknown (unknown) or '
                             'every instruction (all) from the start pose turned each of the four ways, '
                             'the turns free; the result is then the same from every start heading')
    parser.add_argument('--segmentation', choices=SEGMENTATIONS, default='gold',
                        help="multi: the corpus's sentences (default), the planner's splitter on the "
                             "paragraph's own text, or the corpus's sentences joined into one sequence "
                             "(the decoder's state runs on across their ends)")
    parser.add_argument('--split', choices=SPLITS, default='test',
                        help="score each fold's test map (default) or its validation split: single, "
                             "its validation sentences; multi, its validation paragraphs (on its "
                             "training maps; strict start, gold sentences; any --start-heading)")
    parser.add_argument('--lang', choices=tuple(corpus.LANGUAGES),
                        help='instruction language (default: the one the models were trained on)')
    parser.add_argument('--speaker', metavar='DIR',
                        help='rerank the final beam (--decode beam) with the speakers in DIR '
                             '(law-nav train-speaker; per-map folders like --models; default: none)')
    parser.add_argument('--speaker-weight', type=weight, default=0.0, metavar='W',
                        help="choose the route maximising (1 - W) follower + W speaker log-probability; "
                             "'auto': the W (and norm) stored with each speaker, one for single "
                             "sentences and one for paragraphs, as the planner uses them; 'sweep': the "
                             "best W in 0, 0.1, ..., 0.9 (and norm) on the validation sentences (multi: "
                             "paragraphs) of the follower's fold, printed")
    parser.add_argument('--speaker-norm', choices=rerank.NORMS, default='sum',
                        help="the speaker's log-probability as it is, or per word (ignored with auto "
                             "and sweep)")
    parser.add_argument('--save-weight', action='store_true',
                        help="with --speaker-weight sweep: store the chosen W with each speaker (its "
                             "weights.json, for this task's kind: single sentences or paragraphs), "
                             "where 'auto' and the planner find it")
    parser.add_argument('--predictions',
                        help='write JSON lines {id, map, task, actions, final_pose} (default: none)')
    parser.add_argument('--threads', type=int, default=1, help='torch CPU threads')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    args = parser.parse_args(argv)
    try:
        check_split(args.split, args.start, args.start_heading, args.segmentation, args.speaker)
    except ValueError as e:
        parser.error(str(e))
    if args.save_weight and args.speaker_weight != 'sweep':
        parser.error('--save-weight stores the choice of --speaker-weight sweep')
    torch.set_num_threads(args.threads)
    out = open(args.predictions, 'w') if args.predictions else None
    try:
        report = evaluate(args.models, args.task, args.decode, args.beam, args.map or MAPS, args.limit,
                          args.members, out, args.start, args.start_heading, args.segmentation, args.lang,
                          args.speaker, args.speaker_weight, args.speaker_norm, args.split,
                          args.reorient, args.save_weight)
    except (ModelError, WorldError) as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    finally:
        if out is not None:
            out.close()
    if args.json:
        print(json.dumps(report))
    else:
        print(f'{args.task} {args.decode}: accuracy {100 * report["accuracy"]:.2f} '
              f'(+/- {100 * report["stderr"]:.2f}) on {report["n"]}')
        for h, r in report.get('headings', {}).items():
            u = r['unknown_start']
            print(f'  start heading {h}: {100 * r["accuracy"]:.2f}; unknown-start {100 * u["accuracy"]:.2f} '
                  f'on {u["n"]}')
        for m, r in report['per_map'].items():
            print(f'  {m}: {100 * r["accuracy"]:.2f} on {r["n"]}')
        print('  within ' + ' '.join(f'{d}: {100 * v:.2f}' for d, v in report['within'].items()))
        for m, c in report.get('speaker', {}).get('maps', {}).items():
            shown = ', '.join(f'{k} {v["weight"]} norm {v["norm"]}' for k, v in c['stored'].items()) \
                if 'stored' in c else f'{c["weight"]} norm {c["norm"]}'
            print(f'  {m}: speaker weight {shown} (weight 0, the beam alone: '
                  f'{100 * c["beam_accuracy"]:.2f})')
            for norm, accuracies in c.get('validation', {}).items():
                print(f'    validation ({c["validation_n"]}) {norm}: ' +
                      ' '.join(f'{w}: {100 * a:.2f}' for w, a in accuracies.items()))
    return 0
