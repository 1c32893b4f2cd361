"""``law-nav draw``: a world and routes as a PNG (the drawing itself is ``law_nav.draw``).

What to draw:
  --example ID --models DIR        the gold and the predicted route of a corpus example side by side
                                   (ID "12-3" is a sentence, "12" a paragraph; DIR as law-nav evaluate)
  --instruction TEXT --start X Y H the route the model takes for any instruction on --world
  --bag PATH [--episode N]         every episode of a recorded bag (--out is then a folder, one
                                   episode-NNNN.png each), or only its N-th (1 = the first recorded)
  --world W                        alone: just the map
"""
import argparse
import sys
from pathlib import Path

import torch

from law_nav import bag, draw, pictures, progress
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter
from law_nav_sim.world import WorldError, load_world


def main(argv=None, prog='law-nav draw'):
    """Write the PNG(s); print where and how large."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=HelpFormatter)
    pictures.add_route_options(parser)
    parser.add_argument('--bag', help='a bag written by law-nav record: draw its episodes (default: none)')
    parser.add_argument('--episode', type=int,
                        help='with --bag: only the N-th episode (1 = the first; default: all)')
    args = parser.parse_args(argv)
    if args.bag and (args.example or args.instruction):
        parser.error('--bag draws recorded routes: no --example or --instruction with it')
    if args.episode is not None and not args.bag:
        parser.error('--episode needs --bag')
    torch.set_num_threads(1)
    out = Path(args.out)
    try:
        if args.bag:
            routes = pictures.bag_routes(args.bag, args.episode)
            folder = len(routes) > 1 or out.suffix.lower() != '.png'
            paths = [out / f'episode-{n:04d}.png' for n, _ in routes] if folder else [out]
            (out if folder else out.parent).mkdir(parents=True, exist_ok=True)
            written = list(progress.bar(draw.save_routes(list(zip(paths, (r for _, r in routes)))),
                                        desc='pictures', total=len(paths), unit='picture'))
        else:
            if args.example or args.instruction:
                fig = pictures.route_picture(pictures.decode_options(args))
            else:
                fig = draw.route_figure(load_world(args.world), [draw.Panel(f'world {args.world}')])
            out.parent.mkdir(parents=True, exist_ok=True)
            written = [(out, draw.save(fig, out))]
        w, h = written[-1][1]
        print(f'wrote {len(written)} picture{"s" if len(written) != 1 else ""} ({w} x {h} px): '
              + (str(written[0][0]) if len(written) == 1 else f'{out}/episode-*.png'))
    except (pictures.PictureError, ModelError, WorldError, bag.BagError) as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':   # pragma: no cover
    sys.exit(main())
