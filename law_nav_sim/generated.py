"""Generated SAIL-like worlds: random hall graphs with the corpus's floors, wall paintings and items.

A world is built from straight corridors, as the corpus maps are: each corridor runs 2-6 halls along
a row or a column, through a cell already built (so the world is connected), has one floor
(concrete, the corpus's most common, twice as likely as each other) and its wall paintings in runs.
Corridors are added until the world has a number of halls drawn in 36-44 (the last corridor may
add a few more: 36-48 over gen-0 ... gen-199; the corpus maps have 40-41) inside a 6-9 by 6-9 box.
Items go on 9-11 of the cells: the barstool once and each other item twice, as on the corpus maps.
``generate(name)`` is a pure function of the name ``gen-<n>``: the same n, the same world.
"""
import random
import re

from law_nav_sim.world import FLOORS, ITEMS, STEP, WALLS, Hall, World, WorldError

PREFIX = 'gen-'
NAME = re.compile(PREFIX + r'(\d+)')
HALLS = (36, 44)        # the halls a world is built up to, drawn in this range
BOX = (6, 9)            # width and height of the box its cells lie in, each drawn in this range
CORRIDOR = (2, 6)       # halls of one corridor
WALL_CHANGE = 0.3       # chance that the next hall of a corridor has another wall painting
FLOOR_WEIGHTS = [2 if f == 'concrete' else 1 for f in FLOORS]
ITEM_COUNTS = {item: 1 if item == 'barstool' else 2 for item in ITEMS}


def is_generated(name):
    """Whether ``name`` names a generated world (``gen-<n>``)."""
    return NAME.fullmatch(str(name)) is not None


def corridor(rng, through, width, height):
    """The cells of a straight corridor through cell ``through``, inside the box, in order."""
    heading = rng.choice((90, 180))          # along a row (east) or a column (south)
    dx, dy = STEP[heading]
    length = rng.randint(*CORRIDOR)
    back = rng.randint(0, length)
    cells = [(through[0] + dx * (i - back), through[1] + dy * (i - back)) for i in range(length + 1)]
    return [(x, y) for x, y in cells if 0 <= x < width and 0 <= y < height]


def generate(name):
    """The world ``gen-<n>`` (WorldError for another name)."""
    found = NAME.fullmatch(str(name))
    if found is None:
        raise WorldError(f'{name!r} is not a generated world name ({PREFIX}<n>)')
    rng = random.Random(int(found.group(1)))
    width, height = rng.randint(*BOX), rng.randint(*BOX)
    halls = {}
    target = rng.randint(*HALLS)
    start = (rng.randrange(width), rng.randrange(height))
    while len(halls) < target:
        cells = sorted({c for pair in halls for c in pair}) or [start]
        line = corridor(rng, rng.choice(cells), width, height)
        floor = rng.choices(FLOORS, FLOOR_WEIGHTS)[0]
        wall = rng.choice(WALLS)
        for a, b in zip(line, line[1:]):
            if rng.random() < WALL_CHANGE:
                wall = rng.choice(WALLS)
            halls.setdefault(frozenset((a, b)), Hall(floor, wall))
    cells = sorted({c for pair in halls for c in pair})
    placed = [item for item, n in ITEM_COUNTS.items() for _ in range(n)]
    placed = rng.sample(placed, rng.randint(9, len(placed)))
    items = dict.fromkeys(cells, '')
    items.update(zip(rng.sample(cells, len(placed)), placed))
    return World(found.group(0), items, halls)
