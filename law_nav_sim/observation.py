"""What the agent sees from a pose: everything along the four straight lines of sight."""
from law_nav_sim.world import DIRECTIONS, STEP


def corridor(world, cell, heading):
    """List the halls seen looking from ``cell`` towards ``heading`` until the corridor ends.

    Each entry names the hall's floor and wall painting and the item at the node it reaches.
    """
    seen = []
    while (hall := world.hall(cell, heading)) is not None:
        dx, dy = STEP[heading]
        cell = (cell[0] + dx, cell[1] + dy)
        seen.append({'floor': hall.floor, 'wall': hall.wall, 'item': world.items[cell]})
        if len(seen) > len(world.halls):   # a corridor cannot be longer than the world
            break
    return seen


def observe(world, pose):
    """Return the line-of-sight view from ``pose`` as a JSON-ready dict of names."""
    x, y, h = pose
    view = {'item': world.items[(x, y)]}
    for name, turn in DIRECTIONS.items():
        halls = corridor(world, (x, y), (h + turn) % 360)
        view[name] = {'blocked': not halls, 'halls': halls}
    return view
