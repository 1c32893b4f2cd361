"""Batched decoding gives, example by example, what decoding each example alone gives.

Greedy: ``greedy.decode`` (one (members x sentences) batch per step) against ``greedy.follow``
(the planner's step-by-step decoder). Beam: ``beam_search.decode`` of all examples at once against
``beam_search.follow`` of each alone. On a few hundred sentences and paragraphs of the held-out map,
with the shipped model when there is one (a tiny trained one otherwise), and on a random model with
the other decoder switches.
"""
import pytest
import torch
from conftest import needs_corpus
from helpers.models import HELD_OUT, held_out_model

from law_nav import beam_search, corpus, folds, greedy
from law_nav.checkpoint import load_policy
from law_nav.model import LAW, Config
from law_nav.policy import Policy

SENTENCES, PARAGRAPHS = 300, 60    # greedy; beam decodes a third as many


def examples(task, n):
    world = corpus.world(HELD_OUT)
    return [(world, e.start, sentences) for e, sentences in folds.examples_of(task, HELD_OUT)[:n]]


@pytest.fixture(scope='module')
def policy():
    return load_policy(held_out_model())


@needs_corpus
@pytest.mark.parametrize('task,n', [('single', SENTENCES), ('multi', PARAGRAPHS)])
def test_batched_greedy_equals_the_step_by_step_decoder(policy, task, n):
    todo = examples(task, n)
    batched = greedy.decode(policy, todo, words=256)     # several batches, each compacted
    for i, (world, start, sentences) in enumerate(todo):
        assert batched[i] == greedy.follow(policy, world, start, sentences), i


@needs_corpus
@pytest.mark.parametrize('task,n', [('single', SENTENCES // 3), ('multi', PARAGRAPHS // 3)])
def test_batched_beam_equals_each_example_alone(policy, task, n):
    todo = examples(task, n)
    batched = beam_search.decode(policy, todo, beam=10)
    for i, (world, start, sentences) in enumerate(todo):
        assert batched[i] == beam_search.follow(policy, world, start, sentences, beam=10), i


@needs_corpus
@pytest.mark.parametrize('config', [dict(init='encoder'), dict(aligner='none'), dict(aligner='high'),
                                    dict(encoder='uni')])
def test_batched_decoders_with_other_switches(config):
    torch.manual_seed(0)
    vocab = load_policy(held_out_model()).vocab
    p = Policy(LAW(Config(vocab_size=len(vocab), emb=16, hidden=16, **config), 3), vocab)
    todo = examples('multi', 12) + examples('single', 40)
    assert greedy.decode(p, todo, max_steps=12) == [greedy.follow(p, *e, max_steps=12) for e in todo]
    assert beam_search.decode(p, todo, beam=4, max_steps=12) == \
        [beam_search.follow(p, *e, beam=4, max_steps=12) for e in todo]
