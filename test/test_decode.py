"""Decoders: beam width 1 equals greedy, walls are never entered, batched greedy equals greedy.follow."""
import pytest
import torch
from conftest import needs_corpus

from law_nav import beam_search, corpus, evaluate, greedy
from law_nav.model import LAW, Config
from law_nav.model_files import ModelError
from law_nav.policy import Policy, Vocabulary

SENTENCES = [['go', 'forward', 'twice'], ['turn', 'left'], ['walk', 'to', 'the', 'chair', 'and', 'stop']]


def policy(members=1, seed=0):
    torch.manual_seed(seed)
    vocab = Vocabulary(['go', 'forward', 'twice', 'turn', 'left', 'walk', 'to', 'the', 'chair', 'stop'])
    return Policy(LAW(Config(vocab_size=len(vocab), emb=8, hidden=8), members), vocab)


def decoding(name, members, seed):
    """A tiny policy, corpus map ``name`` and the start pose of its first single sentence."""
    return policy(members, seed), corpus.world(name), next(e.start for e in corpus.load_single()
                                                          if e.map == name)


@needs_corpus
def test_beam_width_one_is_greedy():
    for seed in range(4):
        for name in ('grid', 'l'):
            p, world, start = decoding(name, members=2, seed=seed)
            for sentences in ([SENTENCES[0]], SENTENCES):
                g = greedy.follow(p, world, start, sentences, max_steps=8)
                b = beam_search.follow(p, world, start, sentences, beam=1, max_steps=8)
                assert b == g


@needs_corpus
def test_beam_paths_are_legal_and_capped():
    p, world, start = decoding('jelly', members=3, seed=1)
    for beam in (2, 5, 10):
        actions, poses = beam_search.follow(p, world, start, SENTENCES, beam=beam, max_steps=6)
        assert len(poses) == len(actions) + 1 and len(actions) <= 6 * len(SENTENCES)
        pose = start
        for a, nxt in zip(actions, poses[1:]):
            pose, ok = world.step(pose, a)
            assert ok and pose == nxt


@needs_corpus
def test_beam_returns_best_scoring_hypotheses_first():
    p, world, start = decoding('grid', members=2, seed=2)
    seeds = [beam_search.Hypothesis(0.0, [], [start])]
    found = beam_search.search(p, [(world, seeds, SENTENCES[2], 5)], beam=5)[0]
    assert 1 <= len(found) <= 5
    assert [h.score for h in found] == sorted((h.score for h in found), reverse=True)
    again = beam_search.search(p, [(world, found, SENTENCES[1], 5)], beam=5)[0]
    assert all(any(h.actions[:len(s.actions)] == s.actions for s in found) for h in again)
    for hypotheses in (found, again):          # one hypothesis per end pose, the best one
        assert len({h.poses[-1] for h in hypotheses}) == len(hypotheses)


@needs_corpus
def test_batched_training_rollout_matches_greedy_follow():
    from law_nav.batch import Data, Table
    from law_nav.greedy import greedy_rows
    p = policy(members=3, seed=3)
    examples = [e for e in corpus.load_single() if e.actions is not None][:12]
    table = Table()
    data = Data(examples, p.vocab, table)
    M = 3
    rows = greedy_rows(p.model, table, data, max_steps=7)
    for m in range(M):
        alone = Policy(LAW.stack(p.model.config, [p.model.member_state(m)]), p.vocab)
        for b, e in enumerate(examples):
            _, poses = greedy.follow(alone, corpus.world(e.map), e.start, [e.tokens], max_steps=7)
            assert table.poses[int(rows[m, b])] == (e.map, poses[-1])


@needs_corpus
def test_bench_loop_policy_decodes_like_the_batched_ensemble():
    from law_nav.bench import LoopPolicy
    p, world, start = decoding('grid', members=3, seed=4)
    assert greedy.follow(LoopPolicy(p), world, start, SENTENCES, max_steps=6) == \
        greedy.follow(p, world, start, SENTENCES, max_steps=6)


@needs_corpus
def test_a_reoriented_search_ends_alike_from_every_start_heading():
    p, world = policy(members=2, seed=3), corpus.world('l')
    unknown = [e for e in corpus.load_single() if corpus.unknown_start(e) and e.map == 'l'][:6]
    for e in unknown:
        ends, firsts, searched = set(), set(), set()
        for heading in corpus.START_HEADINGS:
            start = corpus.with_start_heading(e, heading).start
            (best, *_), = beam_search.finals(p, [(world, start, SENTENCES[:2])], beam=4, max_steps=6,
                                             reorient=[True])
            pose = start
            for action, after in zip(best.actions, best.poses[1:]):
                pose, _ = world.step(pose, action)
                assert pose == after
            turns = best.actions[:best.starts[0]]
            assert list(turns) in [list(t) for t in beam_search.TURNS_TO_FACE]     # the free turns first
            ends.add(best.poses[-1])
            firsts.add(best.segments()[0][1][0])                              # where sentence 1 begins
            searched.add(repr((best.score, best.segments())))                  # the very same search
        assert len(ends) == 1 and len(firsts) == 1 and len(searched) == 1
        plain = beam_search.decode(p, [(world, e.start, SENTENCES[:2])], beam=4, max_steps=6)
        assert beam_search.decode(p, [(world, e.start, SENTENCES[:2])], beam=4, max_steps=6,
                                  reorient=[False]) == plain


@needs_corpus
def test_reorientation_needs_the_beam():
    with pytest.raises(ModelError, match='needs --decode beam'):
        evaluate.decode_all(policy(), [(corpus.world('l'), corpus.load_single()[0].start, SENTENCES[:1])],
                            'greedy', reorient=[True])
