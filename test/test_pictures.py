"""``law-nav draw`` and ``law-nav explain`` write PNGs of the expected size that show something."""
import math

import matplotlib.text
import pytest
from conftest import REPO, needs_corpus
from helpers.bags import DEMO_EPISODES, write_episodes
from PIL import Image

from law_nav import alignment, beam_search, cli, corpus, draw, folds, pictures
from law_nav.checkpoint import load_policy
from law_nav_sim.observation import observe
from law_nav_sim.world import ACTIONS, Pose, load_world

DEMO_TEXT = 'turn right and go forward to the hatrack. turn left and walk forward to the stool'
DEFAULT = str(REPO / 'models' / 'default')
VDEV = str(REPO / 'models' / 'vdev')


def png(path, size):
    """The PNG at ``path`` is ``size`` (inches) at draw.DPI and is not a blank page."""
    with Image.open(path) as image:
        assert image.format == 'PNG'
        assert image.size == (int(size[0] * draw.DPI), int(size[1] * draw.DPI))
        colours = image.convert('RGB').getcolors(1 << 20)
        assert len(colours) > 50 and max(n for n, _ in colours) < 0.95 * image.size[0] * image.size[1]


def test_the_demo_world_alone_and_with_an_instruction(tmp_path, capsys):
    demo = load_world('demo')
    assert cli.main(['draw', '--world', 'demo', '--out', str(tmp_path / 'map.png')]) == 0
    png(tmp_path / 'map.png', draw.route_figsize(demo, 1))
    argv = ['--instruction', DEMO_TEXT, '--world', 'demo', '--start', '0', '0', '90', '--models', DEFAULT]
    assert cli.main(['draw', *argv, '--out', str(tmp_path / 'route.png')]) == 0
    png(tmp_path / 'route.png', draw.route_figsize(demo, 1, DEMO_TEXT))
    assert cli.main(['explain', *argv, '--out', str(tmp_path / 'explain.png')]) == 0
    d = pictures.decode_instruction(DEFAULT, 'demo', (0, 0, 90), DEMO_TEXT)
    sentences = [corpus.tokenize(t) for t in corpus.split_sentences(DEMO_TEXT)]
    _, poses = beam_search.follow(load_policy(DEFAULT), demo, Pose(0, 0, 90), sentences)
    assert len(d.segments) == 2 and alignment.poses_of(d.segments) == poses == d.panels[0].poses
    (w1, h1), (w2, h2) = draw.route_figsize(demo, 1, DEMO_TEXT), draw.attention_figsize(d.segments)
    png(tmp_path / 'explain.png', (max(w1, w2), h1 + h2))
    assert 'wrote' in capsys.readouterr().out


def test_bad_requests_say_what_is_wrong(tmp_path, capsys):
    out = str(tmp_path / 'x.png')
    assert cli.main(['draw', '--instruction', 'go', '--start', '9', '9', '0', '--models', DEFAULT,
                     '--out', out]) == 1
    assert 'not a node' in capsys.readouterr().err
    assert cli.main(['draw', '--instruction', 'go', '--models', str(tmp_path), '--out', out]) == 1
    assert 'member-' in capsys.readouterr().err
    assert cli.main(['draw', '--bag', str(tmp_path), '--out', out]) == 1
    assert 'not a bag' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(['explain', '--out', out])
    assert not (tmp_path / 'x.png').exists()


@needs_corpus
def test_a_corpus_paragraph_gold_and_predicted_and_its_heat_maps(tmp_path):
    e, sentences = next((e, s) for e, s in folds.examples_of('multi', 'l') if len(s) == 3)
    assert cli.main(['draw', '--example', e.id, '--models', VDEV, '--out', str(tmp_path / 'p.png')]) == 0
    world = load_world('l')
    png(tmp_path / 'p.png', draw.route_figsize(world, 2, e.text))
    assert cli.main(['explain', '--example', e.id, '--models', VDEV, '--decode', 'greedy',
                     '--out', str(tmp_path / 'e.png')]) == 0
    d = pictures.decode_example(VDEV, e.id, 'greedy')
    assert len(d.segments) == 3 and [p.title.split()[0] for p in d.panels] == ['gold', 'predicted']
    assert d.panels[0].poses == e.path and d.category in pictures.CATEGORIES
    (w1, h1), (w2, h2) = draw.route_figsize(world, 2, e.text), draw.attention_figsize(d.segments)
    png(tmp_path / 'e.png', (max(w1, w2), h1 + h2))


@needs_corpus
def test_every_episode_of_a_bag(tmp_path, capsys):
    e, _ = folds.examples_of('single', 'l')[0]
    start, goal = ({'x': p.x, 'y': p.y, 'heading': p.heading} for p in (e.start, e.goal))
    episodes = []
    for i, final in enumerate((goal, start)):
        episodes.append(({'id': e.id, 'task': 'single', 'map': 'l', 'start': start, 'goal': goal,
                          'sentences': [e.text], 'instruction_id': f'{e.id}@{i}'},
                         {'id': f'{e.id}@{i}', 'status': 'stopped', 'actions': [], 'poses': [start, final],
                          'final_pose': final}))
    write_episodes(tmp_path / 'run', episodes)
    assert cli.main(['draw', '--bag', str(tmp_path / 'run'), '--out', str(tmp_path / 'all')]) == 0
    files = sorted(p.name for p in (tmp_path / 'all').iterdir())
    assert files == ['episode-0001.png', 'episode-0002.png']
    titles = [title for _, (_, _, title, _) in pictures.bag_routes(tmp_path / 'run')]
    assert 'success' in titles[0] and 'success' not in titles[1]
    assert cli.main(['draw', '--bag', str(tmp_path / 'run'), '--episode', '2',
                     '--out', str(tmp_path / 'two.png')]) == 0
    png(tmp_path / 'two.png', draw.route_figsize(load_world('l'), 2, e.text))
    assert cli.main(['draw', '--bag', str(tmp_path / 'run'), '--episode', '3',
                     '--out', str(tmp_path / 'three.png')]) == 1
    assert 'episodes 1 to 2' in capsys.readouterr().err


def pixels(path):
    with Image.open(path) as image:
        return image.convert('RGBA').tobytes()


def test_bag_pictures_are_the_full_drawing_pixel_for_pixel(tmp_path):
    """``draw --bag`` draws every episode on one reused figure (the world drawn once): each picture
    equals what ``route_figure`` draws for that episode alone, nothing left from the one before."""
    write_episodes(tmp_path / 'run', DEMO_EPISODES)
    assert cli.main(['draw', '--bag', str(tmp_path / 'run'), '--out', str(tmp_path / 'all')]) == 0
    routes = pictures.bag_routes(tmp_path / 'run')
    assert [len(panels) for _, (_, panels, _, _) in routes] == [1, 1]   # no gold: not a corpus id
    for n, route in routes:
        draw.save(draw.route_figure(*route), tmp_path / f'alone-{n}.png')
        assert pixels(tmp_path / 'all' / f'episode-{n:04d}.png') == pixels(tmp_path / f'alone-{n}.png'), n


def drawn_inside(fig, texts):
    """Whether every one of ``texts`` (Text artists of ``fig``, drawn) lies wholly inside the figure."""
    renderer = fig.canvas.get_renderer()
    return all(fig.bbox.contains(*box.min) and fig.bbox.contains(*box.max)
               for box in (t.get_window_extent(renderer) for t in texts))


def texts_of(fig, words):
    return [t for t in fig.findobj(matplotlib.text.Text) if t.get_text() in words]


def test_explain_and_world_pictures_show_a_compass_the_whole_colour_bar_label_and_headings_in_words(tmp_path):
    d = pictures.decode_instruction(DEFAULT, 'demo', (0, 0, 180), 'go forward')   # one short heat map
    assert d.title == '1 sentence on world demo from (0, 0) facing south'
    explained = pictures.explain_picture(d)
    world = draw.route_figure(load_world('demo'), [draw.Panel('world demo')])
    for name, fig in (('explain', explained), ('world', world)):
        draw.save(fig, tmp_path / f'{name}.png')
        compass = texts_of(fig, ('N', 'E', 'S', 'W'))
        assert sorted(t.get_text() for t in compass) == ['E', 'N', 'S', 'W'] and drawn_inside(fig, compass)
    [label] = texts_of(explained, ('attention weight (mean over the ensemble)',))
    assert drawn_inside(explained, [label])


@needs_corpus
def test_beam_route_is_cut_where_the_search_ended_each_sentence():
    policy = load_policy(REPO / 'models' / 'vdev' / 'l')
    world = load_world('l')
    for e, sentences in folds.examples_of('multi', 'l')[:2]:
        segments = alignment.route(policy, world, e.start, sentences, 'beam', 4)
        beams = [[beam_search.Hypothesis(0.0, [], [e.start])]]
        for tokens in sentences:
            beams.append(beam_search.search_sentence(policy, world, beams[-1], tokens, 4))
        assert alignment.poses_of(segments) == beams[-1][0].poses
        logp = 0.0
        for s in segments:     # the cut reproduces the search's own score of the route
            probs, _ = policy.trace(s.words, [observe(world, p) for p in s.poses][:len(s.decisions)])
            logp += sum(math.log(probs[t, ACTIONS.index(a)]) for t, a in enumerate(s.decisions))
        assert abs(logp - beams[-1][0].score) < 1e-3, e.id
