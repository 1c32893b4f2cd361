import pytest
from conftest import CORPUS_REASON, MISSING
from helpers.routes import ITEMS_SEEN, ROUTES

from law_nav_sim.episode import Episodes
from law_nav_sim.world import Pose, WorldError


@pytest.fixture
def episodes():
    e = Episodes()
    e.reset('demo', [0, 0, 90])
    return e


def test_stop_summarises_the_episode_and_continues_from_there(episodes):
    episodes.act('forward')
    episodes.act('left')           # facing north at (1, 0): a wall
    blocked, _ = episodes.act('forward')
    assert blocked['result'] == 'blocked' and blocked['pose'] == {'x': 1, 'y': 0, 'heading': 0}
    obs, summary = episodes.act('stop')
    assert (obs['result'], obs['episode'], obs['step']) == ('stopped', 1, 4)
    assert summary == {
        'episode': 1, 'world': 'demo', 'start': {'x': 0, 'y': 0, 'heading': 90},
        'path': [{'x': 0, 'y': 0, 'heading': 90}, {'x': 1, 'y': 0, 'heading': 90},
                 {'x': 1, 'y': 0, 'heading': 0}, {'x': 1, 'y': 0, 'heading': 0}],
        'actions': ['forward', 'left', 'forward', 'stop'], 'final_pose': obs['pose']}
    nxt, _ = episodes.act('right')
    assert (nxt['episode'], nxt['step'], nxt['pose']) == (2, 1, {'x': 1, 'y': 0, 'heading': 90})
    _, summary = episodes.act('stop')
    assert summary['start'] == obs['pose'] and summary['actions'] == ['right', 'stop']


@pytest.mark.parametrize('data', ['jump', '', ' forward', 'Forward', 'forward\n', 'ö' * 5000])
def test_rejected_actions_change_nothing_but_seq(episodes, data):
    before, _ = episodes.act('forward')
    obs, summary = episodes.act(data)
    assert summary is None and (obs['result'], obs['last_action']) == ('rejected', None)
    assert 'unknown action' in obs['error'] and len(obs['error']) < 200
    shown = repr(data[:40]) + (f' (first 40 of {len(data)} characters)' if len(data) > 40 else '')
    assert obs['error'] == \
        f'unknown action {shown}: the data must be exactly one of forward, left, right, stop'
    assert obs['seq'] == before['seq'] + 1
    assert {k: obs[k] for k in ('episode', 'step', 'pose', 'view')} == \
           {k: before[k] for k in ('episode', 'step', 'pose', 'view')}


def test_seq_never_resets_and_bad_resets_change_nothing(episodes):
    episodes.act('forward')
    obs = episodes.reset('demo', [3, 2, 270])
    assert (obs['seq'], obs['episode'], obs['result'], obs['step']) == (3, 2, 'reset', 0)
    for world, start in (('nowhere', [0, 0, 0]), ('demo', [9, 9, 0]), ('demo', [0, 0]),
                         ('demo', [0, 0, 45])):
        with pytest.raises(WorldError):
            episodes.reset(world, start)
    assert (episodes.seq, episodes.episode, episodes.pose) == (3, 2, Pose(3, 2, 270))


@pytest.mark.parametrize('name', ROUTES)
def test_hand_written_routes(name):
    world, start, steps, views = ROUTES[name]
    if world != 'demo' and MISSING:
        pytest.skip(CORPUS_REASON)
    e = Episodes()
    obs = e.reset(world, list(start))
    seen = {0: obs}
    assert obs['pose'] == {'x': start[0], 'y': start[1], 'heading': start[2]}
    for i, (action, result, pose) in enumerate(steps, 1):
        obs, _ = e.act(action)
        seen[i] = obs
        assert (obs['last_action'], obs['result']) == (action, result), (name, i)
        assert obs['pose'] == {'x': pose[0], 'y': pose[1], 'heading': pose[2]}, (name, i)
    for i, expected in views.items():
        assert seen[i]['view'] == expected, (name, i)


def test_the_routes_cover_walls_dead_ends_and_every_item():
    items = {v['item'] for *_, views in ROUTES.values() for v in views.values()} | \
        {h['item'] for *_, views in ROUTES.values() for v in views.values()
         for d in ('forward', 'left', 'right', 'behind') for h in v[d]['halls']}
    assert items - {''} == ITEMS_SEEN
    for world in ('demo', 'grid', 'jelly', 'l'):
        results = [r for w, _, steps, _ in ROUTES.values() if w == world for _, r, _ in steps]
        assert 'blocked' in results, world
    dead_ends = [v for *_, views in ROUTES.values() for v in views.values()
                 if sum(v[d]['blocked'] for d in ('forward', 'left', 'right', 'behind')) == 3]
    assert len(dead_ends) >= 4


def test_data_rejected_right_after_a_stop_reports_the_next_episode(episodes):
    episodes.act('forward')
    stopped, _ = episodes.act('stop')
    rejected, summary = episodes.act('jump')
    assert summary is None and (stopped['episode'], stopped['step']) == (1, 2)
    assert (rejected['result'], rejected['episode'], rejected['step']) == ('rejected', 2, 0)
    assert (rejected['pose'], rejected['view']) == (stopped['pose'], stopped['view'])
    moved, _ = episodes.act('right')
    assert (moved['episode'], moved['step']) == (2, 1)   # the episode the rejected data reported
    _, summary = episodes.act('stop')
    assert summary['episode'] == 2 and summary['actions'] == ['right', 'stop']
