"""The planner's default decoding with the shipped default model and speaker, on the demo world.

The defaults (``Settings()``: beam 10, reorientation first, the speaker's stored weights) follow
the demo instruction to the bar stool, and an instruction that names only where to go reaches the
bar stool from every start heading: the robot's heading does not decide the route.
"""
import pytest
from conftest import REPO
from helpers.loop import InProcess

from law_nav import decoding, rerank
from law_nav.checkpoint import load_policy
from law_nav.demo import DEMO_INSTRUCTION
from law_nav.planner.settings import Settings
from law_nav.ros.planner_node import DEFAULT_SPEAKER, shipped_model

BAR_STOOL = {'x': 2, 'y': 2}     # law_nav_sim/worlds/demo.xml
LANDMARKS_ONLY = 'walk to the hatrack. then go to the bar stool'


@pytest.fixture(scope='module')
def default_planner():
    """An in-process planner with every default setting, the shipped default model and speaker."""
    policy = load_policy(shipped_model('default'))
    loop = InProcess(policy, **{f: getattr(Settings, f) for f in Settings.descriptions()})
    loop.planner.reranker = decoding.load_reranker(shipped_model(DEFAULT_SPEAKER), 'auto', policy.meta)
    yield loop
    loop.planner.close()


def test_the_defaults_are_beam_reorientation_and_the_stored_speaker_weights():
    s = Settings()
    assert (s.decode, s.beam_width, s.reorient, s.speaker_weight) == ('beam', 10, 'first', 'auto')
    assert set(rerank.stored_weights(shipped_model(DEFAULT_SPEAKER))) == set(rerank.KINDS)


def test_the_demo_instruction_reaches_the_bar_stool(default_planner):
    default_planner.reset('demo', [0, 0, 90])
    out = default_planner.run(DEMO_INSTRUCTION)
    assert out['status'] == 'stopped', out
    assert {k: out['final_pose'][k] for k in 'xy'} == BAR_STOOL, out


@pytest.mark.parametrize('heading', [0, 90, 180, 270])
def test_landmarks_alone_reach_the_bar_stool_from_every_heading(default_planner, heading):
    default_planner.reset('demo', [0, 0, heading])
    out = default_planner.run(LANDMARKS_ONLY)
    assert out['status'] == 'stopped', out
    assert {k: out['final_pose'][k] for k in 'xy'} == BAR_STOOL, (heading, out['actions'])


def test_the_shipped_models_fit_in_their_budget():
    """models/ stays under 48 MB (every checkpoint stays in git history)."""
    assert sum(f.stat().st_size for f in (REPO / 'models').rglob('*') if f.is_file()) < 48e6
