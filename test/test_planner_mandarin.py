"""Mandarin instructions end to end over real DDS: a Mandarin model in the planner node, the sim.

Runs on a tiny Mandarin model trained here through ``law-nav train --lang zh``, and also on the
shipped ``models/default-zh`` once it exists (CI allows no skips, so that case is only generated
when the folder holds member files).
"""
import random
import re

import pytest
from conftest import REPO, needs_corpus
from helpers.graph import TIMEOUT, running
from helpers.models import HELD_OUT, MANDARIN, mandarin_model

from law_nav import corpus, greedy
from law_nav.checkpoint import load_policy
from law_nav.demo import DEMO_INSTRUCTION
from law_nav_sim.world import Pose

pytestmark = needs_corpus
ZH = corpus.language('zh')


def cases(n_single=14, n_paragraphs=3, seed=5):
    """Mandarin corpus texts of the held-out map: random sentences, the two most frequent sentence
    texts (left / right turns, which even a tiny model learns), and paragraphs."""
    single = [e for e in corpus.load_single(lang='zh') if e.map == HELD_OUT]
    paragraphs = [e for e in corpus.load_paragraphs(lang='zh') if e.map == HELD_OUT and e.sentence_ids]
    frequent = [next(e for e in single if e.text == t) for t in ('左转', '右转')]
    rng = random.Random(seed)
    return frequent + rng.sample(single, n_single) + rng.sample(paragraphs, n_paragraphs)


@pytest.fixture(scope='module', params=['tiny'] + (['shipped'] if mandarin_model('shipped') else []))
def graph(request):
    """(model folder, client) with a sim on the held-out map and a planner on a Mandarin model."""
    model = mandarin_model(request.param)
    start = cases()[0].start
    with running(model, sim=(f'world:={HELD_OUT}', f'start:={list(start)}')) as (_, _, c):
        yield model, c


def test_mandarin_corpus_instructions_over_dds_equal_offline_decoding_and_reach_goals(graph):
    model, c = graph
    policy, world = load_policy(model), corpus.world(HELD_OUT)
    assert policy.lang == 'zh'
    reached = 0
    for e in cases():
        out = c.instruct(e.text, TIMEOUT, min_seq=c.reset_to(e.start))
        sentences = [ZH.tokenize(s) for s in ZH.split_sentences(e.text)]
        assert all(len(t) == 1 or t.isascii() for s in sentences for t in s)   # characters
        actions, poses = greedy.follow(policy, world, e.start, sentences)
        assert (out['actions'], [Pose(**p) for p in out['poses']]) == (actions, poses), e.id
        assert out['status'] in ('stopped', 'max_steps') and out['sentences'] == len(sentences)
        assert 'most words are unknown' not in out['reason'], out['reason']
        final = Pose(**out['final_pose'])
        reached += final == e.goal if not e.sentence_ids else final[:2] == e.goal[:2]
    assert reached >= (2 if model != MANDARIN else len(cases()) // 2)   # the tiny one: the two turns


def test_english_to_a_mandarin_model_says_the_model_expects_mandarin_as_documented(graph):
    _, c = graph
    out = c.instruct(DEMO_INSTRUCTION, TIMEOUT)
    assert out['status'] in ('stopped', 'max_steps') and out['sentences'] == 2
    documented = re.search(r"; 11 words unknown to the model: [^`]*\(lang zh\)",
                           (REPO / 'msg_docs' / 'outcome.md').read_text()).group(0)
    assert out['reason'].endswith(documented)
