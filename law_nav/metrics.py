"""Task metrics, shared by ``law-nav evaluate`` and ``law-nav score`` so their numbers agree exactly.

- ``single``: success iff the final x, y and heading equal the gold final pose.
- ``multi``: success iff the final x and y equal the final cell of the paragraph's own gold path
  (``Paragraph.xml``); the heading does not count.
- ``within[d]``: the fraction of examples whose final cell is at most d hops (halls on the shortest
  route in the map) from the goal cell, for d = 0..3.

Several folds are averaged weighted by their sizes, which is the same as pooling their examples:
``summarize`` takes the pooled per-example results.
"""
from law_nav.corpus import world

TASKS = ('single', 'multi')
WITHIN = (0, 1, 2, 3)


def success(task, goal, final_pose):
    """Whether ``final_pose`` (x, y, heading) solves ``task`` for the gold final pose ``goal``."""
    if task not in TASKS:
        raise ValueError(f'unknown task {task!r}; use one of {TASKS}')
    n = 3 if task == 'single' else 2
    return tuple(final_pose[:n]) == tuple(goal[:n])


def result(task, example_id, map_name, goal, final_pose):
    """One example's outcome: {id, map, success, hops} (hops from the final cell to the goal cell)."""
    return {'id': example_id, 'map': map_name, 'success': success(task, goal, final_pose),
            'hops': world(map_name).hops(final_pose, goal)}


def summarize(results):
    """Pool per-example results into {n, accuracy, per_map: {map: {n, accuracy}}, within}."""
    results = list(results)

    def rate(rows, ok):
        return sum(1 for r in rows if ok(r)) / len(rows) if rows else 0.0

    per_map = {}
    for r in results:
        per_map.setdefault(r['map'], []).append(r)
    return {'n': len(results), 'accuracy': rate(results, lambda r: r['success']),
            'per_map': {m: {'n': len(rows), 'accuracy': rate(rows, lambda r: r['success'])}
                        for m, rows in sorted(per_map.items())},
            'within': {str(d): rate(results, lambda r, d=d: r['hops'] <= d) for d in WITHIN}}
