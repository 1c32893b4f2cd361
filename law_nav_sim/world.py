"""A SAIL world: intersections with objects, hallways with floors and wall paintings.

Conventions (as in the corpus): x grows to the right, y grows downward; heading 0 faces
north (y - 1), 90 east (x + 1), 180 south (y + 1), 270 west (x - 1). ``right`` adds 90
to the heading and ``left`` subtracts 90.
"""
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

ACTIONS = ('forward', 'left', 'right', 'stop')
HEADINGS = (0, 90, 180, 270)
STEP = {0: (0, -1), 90: (1, 0), 180: (0, 1), 270: (-1, 0)}
DIRECTIONS = {'forward': 0, 'left': -90, 'right': 90, 'behind': 180}   # lines of sight, as turns
ITEMS = ('hatrack', 'lamp', 'chair', 'sofa', 'barstool', 'easel')
FLOORS = ('concrete', 'yellow', 'flower', 'grass', 'brick', 'gravel', 'wood', 'blue')
WALLS = ('butterfly', 'fish', 'tower')
CORPUS_WORLDS = {'grid': 'map-grid.xml', 'jelly': 'map-jelly.xml', 'l': 'map-l.xml'}
DEMO_WORLD = Path(__file__).with_name('worlds') / 'demo.xml'


COMPASS = {0: 'north', 90: 'east', 180: 'south', 270: 'west'}   # headings as every output says them
MIRROR = '-mirror'          # name suffix of a mirrored world


class Pose(NamedTuple):
    """A cell and a heading in degrees (0, 90, 180 or 270; -1 only in raw corpus paths)."""

    x: int
    y: int
    heading: int


def say_pose(x, y, heading):
    """'(2, 0) facing east' (a heading that is not one of the four, such as -1, as its number)."""
    return f'({x}, {y}) facing {COMPASS.get(heading, heading)}'


def mirror_pose(pose):
    """The pose in the mirrored world: x -> -x, east <-> west (an unknown heading -1 stays -1)."""
    x, y, h = pose
    return Pose(-x, y, h if h in (-1, 0, 180) else 360 - h)


@dataclass(frozen=True)
class Hall:
    """A hallway segment between two neighbouring intersections."""

    floor: str
    wall: str


class WorldError(ValueError):
    """A world that cannot be found or read."""


# The corpus when LAW_NAV_DATA is not set: shared/sail beside the law_nav source checkout (the
# folder with package.xml that holds law_nav_sim/; an editable or symlinked install is one), found
# from this file, never from the working directory. An installed copy has no default.
CHECKOUT = Path(__file__).resolve().parents[1]
POINT_AT_CORPUS = ('Point LAW_NAV_DATA at the folder that holds maps/chen_mooney/ and '
                   'instructions/chen_mooney/; `law-nav corpus check` lists what is missing, README.md '
                   'says where to get it.')
DEFAULT_CORPUS = CHECKOUT.parent / 'shared' / 'sail' if (CHECKOUT / 'package.xml').is_file() else None


def data_root():
    """Return the SAIL corpus folder: ``$LAW_NAV_DATA``, else ``DEFAULT_CORPUS``.

    The default does not depend on the working directory: it is ``../shared/sail`` seen from the
    checkout. An installed law_nav (colcon, pip) has none: WorldError says to set LAW_NAV_DATA.
    """
    if 'LAW_NAV_DATA' in os.environ:
        return Path(os.environ['LAW_NAV_DATA'])
    if DEFAULT_CORPUS is None:
        raise WorldError(f'no SAIL corpus: {corpus_source()}. {POINT_AT_CORPUS}')
    return DEFAULT_CORPUS


def corpus_source():
    """Where the corpus folder comes from, for error messages."""
    if 'LAW_NAV_DATA' in os.environ:
        return f'LAW_NAV_DATA is {os.environ["LAW_NAV_DATA"]!r}'
    if DEFAULT_CORPUS is None:
        return 'LAW_NAV_DATA is not set, and an installed law_nav has no default corpus'
    return f'LAW_NAV_DATA is not set, so the default {DEFAULT_CORPUS} (beside the checkout) is used'


def missing_corpus_message(path):
    """Explain what to do when a corpus file is not where it should be."""
    return f'SAIL corpus file not found: {path} ({corpus_source()}). {POINT_AT_CORPUS}'


class World:
    """A graph of intersections (cells with an optional item) joined by halls."""

    def __init__(self, name, items, halls):
        """Build a world from {cell: item} and {frozenset({cell, cell}): Hall}."""
        self.name = name
        self.items = dict(items)   # (x, y) -> item name or ''
        self.halls = dict(halls)   # frozenset({(x, y), (x, y)}) -> Hall

    def hall(self, cell, heading):
        """Return the hall leaving ``cell`` towards ``heading``, or None for a wall."""
        dx, dy = STEP[heading]
        return self.halls.get(frozenset((cell, (cell[0] + dx, cell[1] + dy))))

    def step(self, pose, action):
        """Apply one action; return (new pose, ok). A blocked ``forward`` leaves the pose as is."""
        if action not in ACTIONS:
            raise ValueError(f'unknown action {action!r}; expected one of {", ".join(ACTIONS)}')
        x, y, h = pose
        if action == 'left':
            return Pose(x, y, (h - 90) % 360), True
        if action == 'right':
            return Pose(x, y, (h + 90) % 360), True
        if action == 'forward':
            if self.hall((x, y), h) is None:
                return Pose(x, y, h), False
            dx, dy = STEP[h]
            return Pose(x + dx, y + dy, h), True
        return Pose(x, y, h), True

    def mirrored(self):
        """The left-right mirror image (x -> -x): every ``left`` turn becomes a ``right`` one."""
        items = {(-x, y): item for (x, y), item in self.items.items()}
        halls = {frozenset((-x, y) for x, y in pair): hall for pair, hall in self.halls.items()}
        return World(self.name + MIRROR, items, halls)

    def check_pose(self, pose):
        """Raise WorldError unless ``pose`` is on a node with a valid heading."""
        if (pose[0], pose[1]) not in self.items or pose[2] not in HEADINGS:
            raise WorldError(f'pose {tuple(pose)} is not a node and heading of world {self.name}')
        return Pose(*pose)

    def hops(self, a, b):
        """Return the number of halls on the shortest route between cells a and b."""
        a, b = tuple(a[:2]), tuple(b[:2])
        seen, frontier, d = {a}, [a], 0
        while frontier:
            if b in frontier:
                return d
            nxt = []
            for cell in frontier:
                for h in HEADINGS:
                    dx, dy = STEP[h]
                    n = (cell[0] + dx, cell[1] + dy)
                    if n not in seen and self.hall(cell, h) is not None:
                        seen.add(n)
                        nxt.append(n)
            frontier, d = nxt, d + 1
        return float('inf')


def _integer(text, what):
    """``text`` as an int, else WorldError naming ``what``."""
    try:
        return int(text)
    except (TypeError, ValueError):
        raise WorldError(f'{what} must be an integer, not {text!r}') from None


def _name(value, allowed, what):
    """``value`` if it is one of ``allowed``, else WorldError listing them."""
    if value not in allowed:
        raise WorldError(f'unknown {what} {value!r}: use one of {", ".join(a or repr(a) for a in allowed)}')
    return value


def _cell(text, what):
    """An ``"x,y"`` attribute as a cell."""
    parts = (text or '').split(',')
    if len(parts) != 2:
        raise WorldError(f'{what} must be "x,y", not {text!r}')
    return tuple(_integer(v.strip(), what) for v in parts)


def parse_world(path):
    """Read a map in the MacMahon / Chen & Mooney XML schema (see ``worlds/README.md``).

    Anything else is a WorldError that names the problem: not XML, another root element, a node
    without integer x and y or given twice, an unknown item, floor or wall painting, an edge whose
    ends are not nodes of the map, do not neighbour each other, or that is given twice.
    """
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError:
        raise WorldError(missing_corpus_message(path)) from None
    except (ET.ParseError, OSError, UnicodeDecodeError, ValueError) as e:   # a folder, bad bytes
        raise WorldError(f'{path}: not a map XML file ({e})') from None
    if root.tag != 'map':
        raise WorldError(f'{path}: the root element must be <map>, not <{root.tag}>')
    try:
        items, halls = _parse_nodes(root), {}
        for i, edge in enumerate(root.iter('edge'), 1):
            a, b = _cell(edge.get('node1'), f'edge {i}: node1'), _cell(edge.get('node2'), f'edge {i}: node2')
            if a not in items or b not in items:
                missing = ' and '.join(str(c) for c in (a, b) if c not in items)
                raise WorldError(f'edge {a}-{b} is dangling: {missing} is not a node of the map')
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) != 1:
                raise WorldError(f'edge {a}-{b} does not join two neighbouring nodes')
            if frozenset((a, b)) in halls:
                raise WorldError(f'edge {a}-{b} is given twice')
            halls[frozenset((a, b))] = Hall(_name(edge.get('floor'), FLOORS, f'edge {a}-{b}: floor'),
                                            _name(edge.get('wall'), WALLS, f'edge {a}-{b}: wall painting'))
    except WorldError as e:
        raise WorldError(f'{path}: {e}') from None
    return World(root.get('name', Path(path).stem), items, halls)


def _parse_nodes(root):
    """{cell: item} of the map's <node> elements."""
    items = {}
    for i, node in enumerate(root.iter('node'), 1):
        cell = (_integer(node.get('x'), f'node {i}: x'), _integer(node.get('y'), f'node {i}: y'))
        if cell in items:
            raise WorldError(f'node {cell} is given twice')
        items[cell] = _name(node.get('item', ''), ('',) + ITEMS, f'node {cell}: item')
    return items


def load_world(name):
    """Load ``grid``, ``jelly`` or ``l`` from the corpus, ``demo``, or a map file path."""
    key = str(name).lower()
    if key in CORPUS_WORLDS:
        return parse_world(data_root() / 'maps' / 'chen_mooney' / CORPUS_WORLDS[key])
    if key == 'demo':
        return parse_world(DEMO_WORLD)
    if not Path(name).is_file():
        raise WorldError(f'unknown world {name!r}: use grid, jelly, l, demo or a map file path')
    return parse_world(name)
