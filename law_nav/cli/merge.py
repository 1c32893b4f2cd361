"""``law-nav merge``: join ensemble slices trained apart (``law-nav train --member-range A:B``).

Members of an ensemble are independent: each draws its random numbers from its own seed, so
slices can train as separate jobs, on several machines, under any scheduler:

  law-nav train --protocol vdev --held-out l --member-range 0:5 --out slices/l-0
  law-nav train --protocol vdev --held-out l --member-range 5:10 --out slices/l-1
  law-nav merge --out models/mine/l slices/l-0 slices/l-1

The member files are copied unchanged; the slices must share config, vocabulary and options.
"""
import argparse
import json
import sys

from law_nav.checkpoint import merge
from law_nav.model_files import ModelError
from law_nav.options import HelpFormatter


def main(argv=None, prog='law-nav merge'):
    """Merge the slice folders into --out; print the member numbers as JSON."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=HelpFormatter)
    parser.add_argument('slices', nargs='+', help='folders written by law-nav train --member-range')
    parser.add_argument('--out', required=True, help='the ensemble folder to write')
    args = parser.parse_args(argv)
    try:
        members = merge(args.out, args.slices)
    except ModelError as e:
        print(f'{prog}: {e}', file=sys.stderr)
        return 1
    print(json.dumps({'out': args.out, 'members': members}))
    return 0
