from collections import Counter

import pytest
from conftest import needs_corpus

from law_nav_sim import generated
from law_nav_sim.observation import observe
from law_nav_sim.world import (
    ACTIONS,
    DEMO_WORLD,
    FLOORS,
    HEADINGS,
    ITEMS,
    MIRROR,
    WALLS,
    Pose,
    WorldError,
    load_world,
    mirror_pose,
)


@needs_corpus
@pytest.mark.parametrize('name, nodes, halls', [('grid', 28, 40), ('jelly', 38, 41), ('l', 34, 40)])
def test_corpus_worlds_load(name, nodes, halls):
    world = load_world(name)
    assert (len(world.items), len(world.halls)) == (nodes, halls)
    assert load_world(name.upper()).items == world.items


def test_demo_world_loads_by_name_and_by_path():
    world = load_world('demo')
    assert (world.name, len(world.items), len(world.halls)) == ('Demo', 12, 13)
    assert load_world(str(DEMO_WORLD)).halls == world.halls
    vocabulary = {'hatrack', 'lamp', 'chair', 'sofa', 'barstool', 'easel', ''}
    assert set(world.items.values()) <= vocabulary


def test_bad_worlds_are_refused(tmp_path):
    not_xml = tmp_path / 'not.xml'
    not_xml.write_text('hello')
    wrong_root = tmp_path / 'root.xml'
    wrong_root.write_text('<world/>')
    far_edge = tmp_path / 'edge.xml'
    far_edge.write_text('<map><nodes><node x="0" y="0"/><node x="2" y="0"/></nodes>'
                        '<edges><edge node1="0,0" node2="2,0"/></edges></map>')
    for name in ('nowhere', str(tmp_path), not_xml, wrong_root, far_edge):
        with pytest.raises(WorldError):
            load_world(name)


def test_actions_turn_and_move():
    world = load_world('demo')
    start = Pose(0, 0, 90)
    assert world.step(start, 'forward') == (Pose(1, 0, 90), True)
    assert world.step(start, 'left') == (Pose(0, 0, 0), True)
    assert world.step(start, 'right') == (Pose(0, 0, 180), True)
    assert world.step(Pose(0, 0, 0), 'left') == (Pose(0, 0, 270), True)
    assert world.step(start, 'stop') == (start, True)
    assert ACTIONS == ('forward', 'left', 'right', 'stop')
    with pytest.raises(ValueError):
        world.step(start, 'jump')


def test_forward_into_a_wall_is_blocked():
    world = load_world('demo')
    for heading in (0, 270):
        assert world.step(Pose(0, 0, heading), 'forward') == (Pose(0, 0, heading), False)


def test_check_pose():
    world = load_world('demo')
    assert world.check_pose([3, 2, 270]) == Pose(3, 2, 270)
    for bad in ([4, 0, 0], [0, 0, 45], [0, 0, -1]):
        with pytest.raises(WorldError):
            world.check_pose(bad)


def test_mirrored_world_swaps_left_and_right():
    world = load_world('demo')
    mirror = world.mirrored()
    assert mirror.name == world.name + MIRROR and len(mirror.halls) == len(world.halls)
    assert mirror.mirrored().items == world.items and mirror.mirrored().halls == world.halls
    for cell in world.items:
        for h in HEADINGS:
            pose = Pose(*cell, h)
            assert mirror_pose(mirror_pose(pose)) == pose
            seen = observe(world, pose)
            mirrored = observe(mirror, mirror_pose(pose))
            assert (mirrored['left'], mirrored['right']) == (seen['right'], seen['left'])
            assert (mirrored['forward'], mirrored['behind']) == (seen['forward'], seen['behind'])
            for action, twin in zip(ACTIONS, ('forward', 'right', 'left', 'stop')):
                after, ok = world.step(pose, action)
                assert mirror.step(mirror_pose(pose), twin) == (mirror_pose(after), ok)
    assert mirror_pose(Pose(2, 3, -1)) == Pose(-2, 3, -1)


def test_generated_worlds_are_sail_like_connected_and_a_function_of_their_name():
    corpus_names = set(FLOORS), set(WALLS), set(ITEMS)
    for n in range(30):
        world = generated.generate(f'gen-{n}')
        assert world.name == f'gen-{n}' and world.items == generated.generate(f'gen-{n}').items
        assert generated.HALLS[0] <= len(world.halls) <= generated.HALLS[1] + generated.CORRIDOR[1]
        for pair, hall in world.halls.items():
            (ax, ay), (bx, by) = sorted(pair)
            assert abs(ax - bx) + abs(ay - by) == 1 and {(ax, ay), (bx, by)} <= set(world.items)
            assert hall.floor in corpus_names[0] and hall.wall in corpus_names[1]
        first = min(world.items)
        assert all(world.hops(first, cell) < float('inf') for cell in world.items)       # connected
        assert all(any(world.hall(cell, h) for h in HEADINGS) for cell in world.items)   # no lone cell
        placed = Counter(i for i in world.items.values() if i)
        assert set(placed) <= corpus_names[2] and 9 <= sum(placed.values()) <= 11
        assert placed['barstool'] <= 1 and max(placed.values()) <= 2
        xs, ys = {x for x, _ in world.items}, {y for _, y in world.items}
        assert max(xs) - min(xs) < generated.BOX[1] and max(ys) - min(ys) < generated.BOX[1]
    assert generated.generate('gen-1').halls != generated.generate('gen-2').halls
    assert generated.is_generated('gen-12') and not generated.is_generated('gen-') \
        and not generated.is_generated('grid') and not generated.is_generated('gen-1-mirror')
    with pytest.raises(WorldError, match='not a generated world name'):
        generated.generate('gen-x')
