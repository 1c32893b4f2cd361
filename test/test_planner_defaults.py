"""The planner's defaults and the shipped models' budget.

The defaults (``Settings()``) beam-search, rerank with the speaker's stored weights and set off as
the robot faces (no reorientation), as chosen on the default model's validation split
(docs/EXPERIMENTS.md, 2026-12-22). The shipped default model follows the demo instruction to the
bar stool with them, and the shipped Mandarin model its Mandarin text; ``law-nav demo``,
``law-nav up`` and the launch file start the planner with the same decoding.
"""
import ast
import subprocess

import pytest
from conftest import REPO
from helpers.loop import InProcess
from helpers.processes import LAW_NAV

from law_nav import decoding
from law_nav.checkpoint import load_policy
from law_nav.demo import DEMO_INSTRUCTION, DEMO_INSTRUCTIONS
from law_nav.planner.settings import Settings
from law_nav.ros.planner_node import DEFAULT_SPEAKER, shipped_model

BAR_STOOL = {'x': 2, 'y': 2}     # law_nav_sim/worlds/demo.xml


def test_the_defaults():
    s = Settings()
    assert (s.decode, s.beam_width, s.reorient, s.speaker_weight) == ('beam', 10, 'off', 'auto')


@pytest.mark.parametrize('verb', ['demo', 'up'])
def test_demo_and_up_start_the_planner_with_its_default_decoding(verb):
    help_text = subprocess.run(LAW_NAV + [verb, '--help'], capture_output=True, text=True, timeout=120,
                               cwd=REPO).stdout
    assert f'planner decoding (default: {Settings().decode},' in ' '.join(help_text.split())


def test_the_launch_file_starts_the_planner_with_its_default_decoding():
    tree = ast.parse((REPO / 'launch' / 'law_nav.launch.py').read_text())
    [arguments] = [n.value for n in tree.body if isinstance(n, ast.Assign) and n.targets[0].id == 'ARGUMENTS']
    assert dict((name, default) for name, default, _ in ast.literal_eval(arguments))['decode'] == \
        Settings().decode


def test_the_default_model_with_every_default_setting_takes_the_demo_instruction_to_the_bar_stool():
    policy = load_policy(shipped_model('default'))
    loop = InProcess(policy, **vars(Settings()))
    loop.planner.reranker = decoding.load_reranker(shipped_model(DEFAULT_SPEAKER), 'auto', policy.meta)
    loop.reset('demo', [0, 0, 90])
    out = loop.run(DEMO_INSTRUCTION)
    loop.planner.close()
    assert out['status'] == 'stopped', out
    assert {k: out['final_pose'][k] for k in 'xy'} == BAR_STOOL, out


def test_the_mandarin_default_model_with_every_default_setting_takes_its_demo_text_to_the_bar_stool():
    """The text ``law-nav demo --model models/default-zh`` sends (no speaker: the shipped one is English)."""
    loop = InProcess(load_policy(shipped_model('default-zh')), **vars(Settings()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run(DEMO_INSTRUCTIONS['zh'])
    loop.planner.close()
    assert out['status'] == 'stopped', out
    assert {k: out['final_pose'][k] for k in 'xy'} == BAR_STOOL, out


def test_the_shipped_models_fit_in_their_budget():
    """models/ stays under 48 MB (every checkpoint stays in git history)."""
    assert sum(f.stat().st_size for f in (REPO / 'models').rglob('*') if f.is_file()) < 48e6
