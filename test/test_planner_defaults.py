"""The planner's defaults and the shipped models' budget.

The defaults (``Settings()``) decode greedily; with ``decode:=beam`` the planner reorients first and
reranks with the speaker's stored weights. The shipped default model follows the demo instruction
to the bar stool with them.
"""
from conftest import REPO
from helpers.loop import InProcess

from law_nav.checkpoint import load_policy
from law_nav.demo import DEMO_INSTRUCTION
from law_nav.planner.settings import Settings
from law_nav.ros.planner_node import shipped_model

BAR_STOOL = {'x': 2, 'y': 2}     # law_nav_sim/worlds/demo.xml


def test_the_defaults():
    s = Settings()
    assert (s.decode, s.beam_width, s.reorient, s.speaker_weight) == ('greedy', 10, 'first', 'auto')


def test_the_default_model_with_every_default_setting_takes_the_demo_instruction_to_the_bar_stool():
    loop = InProcess(load_policy(shipped_model('default')), **vars(Settings()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run(DEMO_INSTRUCTION)
    loop.planner.close()
    assert out['status'] == 'stopped', out
    assert {k: out['final_pose'][k] for k in 'xy'} == BAR_STOOL, out


def test_the_shipped_models_fit_in_their_budget():
    """models/ stays under 48 MB (every checkpoint stays in git history)."""
    assert sum(f.stat().st_size for f in (REPO / 'models').rglob('*') if f.is_file()) < 48e6
