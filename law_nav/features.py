"""The world-state featurizer y_t: one function for training, evaluation and the planner.

Layout (the authors' 78 features): a one-hot of the item at the node (6), then for forward,
left, right and behind the counts of each wall painting, floor and item along the line of
sight (17) and a blocked flag (1).
"""
import torch

from law_nav_sim.world import DIRECTIONS, FLOORS, ITEMS, WALLS

ITEM_ORDER = ITEMS
SEEN_ORDER = WALLS + FLOORS + ITEMS
INDEX = {name: i for i, name in enumerate(SEEN_ORDER)}
VIEW_FEATURES = len(SEEN_ORDER) + 1                          # one direction's 18 numbers
NUM_FEATURES = len(ITEM_ORDER) + len(DIRECTIONS) * VIEW_FEATURES
BLOCKED = len(ITEM_ORDER) + len(SEEN_ORDER)   # the forward-blocked flag among the features
# each feature's name in SEEN_ORDER (len(SEEN_ORDER) for a blocked flag): the item at the node, then
# every direction's counts; a name's columns are what feature dropout zeroes together
NAME_COLUMNS = torch.tensor([INDEX[n] for n in ITEM_ORDER]
                            + [i for _ in DIRECTIONS for i in range(len(SEEN_ORDER) + 1)])


def direction_counts(view):
    """Return the 18 numbers for one direction: 17 counts, then 1.0 if blocked."""
    counts = [0.0] * (len(SEEN_ORDER) + 1)
    for hall in view['halls']:
        for name in (hall['wall'], hall['floor'], hall['item']):
            if name in INDEX:
                counts[INDEX[name]] += 1.0
    counts[-1] = 1.0 if view['blocked'] else 0.0
    return counts


def featurize(observation):
    """Map an observation dict (``law_nav_sim.observation.observe``) to a list of 78 floats."""
    item = observation['item']
    vec = [1.0 if item == name else 0.0 for name in ITEM_ORDER]
    for direction in DIRECTIONS:
        vec += direction_counts(observation[direction])
    return vec


def featurize_tensor(observations):
    """Stack the features of several observations into a float tensor (n, 78)."""
    return torch.tensor([featurize(o) for o in observations], dtype=torch.float32)
