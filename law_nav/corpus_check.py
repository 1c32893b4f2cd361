"""Check that the SAIL corpus is where law_nav reads it, complete and readable.

The files and counts are those of the Chen & Mooney (2011) release that law_nav reads: three maps,
3,237 single sentences and 706 paragraphs (README.md, "The SAIL corpus"). The Mandarin files are
optional: only ``--lang zh`` needs them.
"""
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from law_nav_sim.world import CORPUS_WORLDS, WorldError, corpus_source, data_root, parse_world

INSTRUCTIONS = 'instructions/chen_mooney'
MAPS = 'maps/chen_mooney'
EXAMPLES = {   # instruction file: (examples expected, needed)
    'SingleSentence.xml': (3237, True), 'Paragraph.xml': (706, True),
    'SingleSentence_Mandarin.xml': (3237, False), 'Paragraph_Mandarin.xml': (706, False)}


@dataclass
class Finding:
    """One file: its path relative to the corpus folder, whether it is fine, and what was found."""

    path: str
    ok: bool
    what: str
    needed: bool = True


def check_map(root, name, file):
    """The map ``file`` parses into a world with intersections and halls."""
    path = f'{MAPS}/{file}'
    if not (root / path).is_file():
        return Finding(path, False, 'missing')
    try:
        world = parse_world(root / path)
    except WorldError as e:
        return Finding(path, False, f'not a map: {e}')
    if not world.items or not world.halls:
        return Finding(path, False, 'a map without intersections or halls')
    return Finding(path, True, f'map {name}: {len(world.items)} intersections, {len(world.halls)} halls')


def check_examples(root, file, expected, needed):
    """The instruction ``file`` parses and holds ``expected`` examples."""
    path = f'{INSTRUCTIONS}/{file}'
    if not (root / path).is_file():
        return Finding(path, False, 'missing' + ('' if needed else ' (optional: only --lang zh needs it)'),
                       needed)
    try:
        found = sum(1 for _ in ET.parse(root / path).getroot().iter('example'))
    except ET.ParseError as e:
        return Finding(path, False, f'not an XML file ({e})', needed)
    if found != expected:
        return Finding(path, False, f'{found:,} examples, expected {expected:,}', needed)
    return Finding(path, True, f'{found:,} examples', needed)


def check(root=None):
    """Return (the corpus folder, a Finding per file); ``root`` defaults to ``data_root()``."""
    root = data_root() if root is None else root
    if not root.is_dir():
        return root, [Finding(str(root), False, f'folder does not exist ({corpus_source()})')]
    return root, [check_map(root, name, file) for name, file in CORPUS_WORLDS.items()] + \
        [check_examples(root, file, *spec) for file, spec in EXAMPLES.items()]


def usable(findings):
    """Whether every needed file is fine."""
    return all(f.ok or not f.needed for f in findings)
