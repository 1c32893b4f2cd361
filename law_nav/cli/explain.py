"""``law-nav explain``: the route the model takes for an instruction and the words it attends to.

One PNG: the map with the route (and, for a corpus example, the gold route beside it), then one heat
map per sentence: the sentence's words (x) by the decisions (y, each labelled with the action taken),
coloured by the ensemble's mean attention weight on each word at that decision.

  law-nav explain --instruction TEXT --world W --start X Y H --out FILE.png
  law-nav explain --example ID --models DIR --out FILE.png
"""
import argparse
import sys

import torch

from law_nav import draw, pictures
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter
from law_nav_sim.world import WorldError


def main(argv=None, prog='law-nav explain'):
    """Write the PNG; print where and how large."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=HelpFormatter)
    pictures.add_route_options(parser)
    args = parser.parse_args(argv)
    if not (args.example or args.instruction):
        parser.error('give --instruction TEXT (with --world and --start) or --example ID')
    torch.set_num_threads(1)
    try:
        w, h = draw.save(pictures.explain_picture(pictures.decode_options(args)), args.out)
    except (pictures.PictureError, ModelError, WorldError) as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    print(f'wrote {args.out} ({w} x {h} px)')
    return 0
