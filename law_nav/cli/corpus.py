"""``law-nav corpus check``: whether the SAIL corpus is where law_nav reads it, complete and readable.

Checks the folder ``$LAW_NAV_DATA`` (default: ``shared/sail`` beside the checkout, whatever the
working directory; README.md, "The SAIL corpus"):
the three maps in maps/chen_mooney/ and the instructions in instructions/chen_mooney/
(3,237 sentences in SingleSentence.xml, 706 paragraphs in Paragraph.xml; the Mandarin files are
optional). Prints one line per file and exits 0 if everything needed is there, 1 if not.
"""
import argparse
import json
from dataclasses import asdict

from law_nav.corpus_check import check, usable
from law_nav.options import HelpFormatter


def main(argv=None, prog='law-nav corpus'):
    """Check the corpus; exit 0 if it is usable, else 1."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=HelpFormatter)
    parser.add_argument('action', choices=('check',), help='what to do: check the corpus files')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    args = parser.parse_args(argv)
    root, findings = check()
    root = root.resolve()
    ok = usable(findings)
    if args.json:
        print(json.dumps({'folder': str(root), 'usable': ok, 'files': [asdict(f) for f in findings]}))
        return 0 if ok else 1
    print(f'SAIL corpus in {root}:')
    for f in findings:
        print(f'  {"ok" if f.ok else ("FAIL" if f.needed else "skip"):<4}  {f.path}: {f.what}')
    if ok:
        print('usable: every file law_nav needs is there')
        return 0
    print('not usable: see README.md, "The SAIL corpus", for where to get it; then point '
          'LAW_NAV_DATA at the folder that holds maps/ and instructions/')
    return 1
