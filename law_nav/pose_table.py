"""Every pose of some worlds as a row: its 78 features, whether forward is blocked, where each action leads.

Batched decoding and training walk many agents at once by row numbers instead of ``observe`` and
``featurize`` per pose: the features of row r are exactly ``featurize(observe(world, pose))``.
"""
from functools import lru_cache

import torch

from law_nav.features import featurize
from law_nav_sim.observation import observe
from law_nav_sim.world import ACTIONS, HEADINGS, Pose


@lru_cache(maxsize=64)
def _rows_of(world):
    """(poses, features (R, 78), next (R, 4) as offsets into the poses) of one world, cached."""
    poses = [Pose(x, y, h) for (x, y) in sorted(world.items) for h in HEADINGS]
    index = {p: i for i, p in enumerate(poses)}
    features = torch.tensor([featurize(observe(world, p)) for p in poses])
    nxt = torch.tensor([[index[world.step(p, a)[0]] for a in ACTIONS] for p in poses])
    return poses, index, features, nxt


class PoseTable:
    """The poses of several worlds, each named by a key (a map name, or the World itself)."""

    def __init__(self, worlds):
        """``worlds``: {key: World}; rows run world by world, in the order given."""
        self.row, self.poses, features, nxt = {}, [], [], []
        for key, world in worlds.items():
            poses, index, f, n = _rows_of(world)
            base = len(self.poses)
            self.row.update({(key, *p): base + i for p, i in index.items()})
            self.poses += [(key, p) for p in poses]
            features.append(f)
            nxt.append(n + base)
        self.features = torch.cat(features)
        self.next = torch.cat(nxt)
        self.blocked = self.next[:, ACTIONS.index('forward')] == torch.arange(len(self.poses))

    def index(self, key, pose):
        """Row of ``pose`` in world ``key``."""
        return self.row[(key, *pose)]


def worlds_table(examples):
    """A PoseTable over the distinct worlds of ``examples`` [(world, pose, sentences)], keyed by World."""
    return PoseTable({w: w for w in dict.fromkeys(e[0] for e in examples)})
