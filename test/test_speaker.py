"""The speaker P(words | route) and pragmatic reranking of the follower's beam.

Tiny followers and speakers are trained by the real training code (``law-nav train``,
``law-nav train-speaker``) on a few examples of fold l.
"""
import json
import shutil

import pytest
import torch
from conftest import needs_corpus
from helpers.loop import InProcess

from law_nav import beam_search, cli, corpus, decoding, evaluate, folds, rerank, speaker
from law_nav.batch import Data, Table
from law_nav.checkpoint import load_policy, save_member
from law_nav.model_files import ModelError
from law_nav.pose_table import worlds_table

FOLD = ['--protocol', 'vdev', '--held-out', 'l', '--limit', '60', '--hidden', '8', '--emb', '8',
        '--members', '2', '--quiet']


@pytest.fixture(scope='module')
def trained(tmp_path_factory):
    """(follower folder, speaker folder) of fold l, trained on 60 examples."""
    root = tmp_path_factory.mktemp('speaker')
    assert cli.main(['train', *FOLD, '--epochs', '1', '--out', str(root / 'follower')]) == 0
    assert cli.main(['train-speaker', *FOLD, '--epochs', '4', '--patience', '1',
                     '--out', str(root / 'speaker')]) == 0
    return root / 'follower', root / 'speaker'


def sentences(n=12):
    """Single-sentence examples (world, start, [tokens]) of map l, and their corpus examples."""
    found = [e for e, _ in folds.examples_of('single', 'l')[:n]]
    return [(corpus.world('l'), e.start, [e.tokens]) for e in found], found


@needs_corpus
def test_training_keeps_each_members_best_validation_epoch_and_stops_on_patience(trained):
    _, folder = trained
    log = [json.loads(line) for line in open(folder / 'train.jsonl')]
    fold = json.loads((folder / 'fold.json').read_text())
    nll = torch.tensor([r['valid_nll_members'] for r in log])
    epochs = [m['epoch'] for m in fold['members']]
    assert epochs == (nll.argmin(0) + 1).tolist()
    assert len(log) == min(4, max(epochs) + 1)              # --patience 1
    assert fold['train'] == 2 * 60 and fold['validation'] <= 60   # mirror images; minus copies


@needs_corpus
def test_a_speaker_file_round_trips_and_foreign_files_are_refused(trained, tmp_path):
    _, folder = trained
    model, vocab, meta = speaker.load(folder)
    assert (model.members, meta['held_out'], vocab.words[2]) == (2, 'l', speaker.END)
    speaker.save(tmp_path / 'speaker-00.pt', model, 1, vocab, meta)
    again, vocab2, _ = speaker.load(tmp_path)
    assert vocab2.words == vocab.words
    for k, v in again.state_dict().items():     # member 1 saved again: one int8 step at most
        w = model.state_dict()[k][1:2]
        step = w.abs().amax(-2, keepdim=True) / 127 if w.dim() > 2 else w.abs().max() / 127
        assert ((v - w).abs() <= step + 1e-3).all(), k
    follower = load_policy(trained[0])
    save_member(tmp_path / 'speaker-01.pt', follower.model, 0, follower.vocab)
    with pytest.raises(ModelError, match='expected format law_nav/speaker-1'):
        speaker.load(tmp_path)
    (tmp_path / 'speaker-01.pt').write_bytes(b'not a checkpoint')
    with pytest.raises(ModelError, match='not a law_nav model file'):
        speaker.load(tmp_path)


@needs_corpus
def test_the_speaker_score_is_a_proper_log_probability_of_the_sentence(trained):
    model, vocab, _ = speaker.load(trained[1])
    examples, found = sentences(6)
    table = Table()
    data = Data(found, vocab, table)
    index = torch.arange(len(found)).expand(model.members, -1)
    tokens, lengths, rows, actions = data.batch(index)
    words, targets = speaker.teacher_forced(tokens, lengths)
    with torch.inference_mode():
        logp = model(table.features[rows], actions, (actions >= 0).sum(-1), words)    # (M, B, N, V)
        mean = logp.exp().mean(0)                                                    # the ensemble's
        assert torch.allclose(mean.sum(-1), torch.ones(mean.shape[:-1]), atol=1e-5)  # sums to 1
        assert (mean[..., 0] < 1e-30).all()                                          # never <pad>
        later = words.clone()
        later[..., 3:] = 2                                                           # other later words
        causal = model(table.features[rows], actions, (actions >= 0).sum(-1), later)
        assert torch.allclose(causal[..., :3, :], logp[..., :3, :], atol=1e-6)
    gold = mean.log().gather(-1, targets.clamp(min=0)[0, ..., None])[..., 0]
    gold = torch.where(targets[0] >= 0, gold, 0.0)                                  # the words and END
    routes = [([table.index(e.map, p) for p in e.path], e.actions) for e in found]
    got = speaker.route_logp(model, vocab, table.features, routes, [e.tokens for e in found])
    assert torch.allclose(torch.tensor(got), gold.sum(-1), atol=1e-4)
    assert all(g < 0 for g in got)


@needs_corpus
def test_weight_zero_is_the_beam_and_weight_one_the_speakers_best(trained):
    policy, (model, vocab, _) = load_policy(trained[0]), speaker.load(trained[1])
    examples, _ = sentences(20)
    scored = decoding.scored_beams(policy, (model, vocab), examples, beam=4)
    assert rerank.chosen(scored, 0.0) == beam_search.decode(policy, examples, beam=4)
    assert rerank.chosen(scored, 0.0, 'word') == beam_search.decode(policy, examples, beam=4)
    assert any(len(s.hypotheses) > 1 for s in scored)
    for s, (_, poses) in zip(scored, rerank.chosen(scored, 1.0)):
        i = next(i for i, h in enumerate(s.hypotheses) if h.poses == poses)
        assert s.speaker[i] == max(s.speaker)
    table = worlds_table(examples)
    s, (world, _, [tokens]) = scored[0], examples[0]
    alone = speaker.route_logp(model, vocab, table.features,
                               [([table.index(world, p) for p in h.poses], h.actions + ['stop'])
                                for h in s.hypotheses], [tokens] * len(s.hypotheses))
    assert torch.allclose(torch.tensor(alone), torch.tensor(s.speaker), atol=1e-4)   # batching


@needs_corpus
def test_evaluate_with_speaker_weight_zero_predicts_exactly_the_beam(trained, tmp_path, capsys):
    follower, spoken = trained
    common = ['evaluate', '--models', str(follower), '--map', 'l', '--limit', '25', '--decode', 'beam',
              '--beam', '4', '--json']
    assert cli.main([*common, '--predictions', str(tmp_path / 'beam.jsonl')]) == 0
    assert cli.main([*common, '--speaker', str(spoken), '--speaker-weight', '0',
                     '--predictions', str(tmp_path / 'w0.jsonl')]) == 0
    assert (tmp_path / 'beam.jsonl').read_text() == (tmp_path / 'w0.jsonl').read_text()
    capsys.readouterr()
    assert cli.main([*common, '--speaker', str(spoken), '--speaker-weight', '0.5']) == 0
    report = json.loads(capsys.readouterr().out.splitlines()[-1])
    beam = [json.loads(line)['final_pose'] for line in open(tmp_path / 'beam.jsonl')]
    goals = [e.goal for e in sentences(25)[1]]
    alone = sum(list(g) == p for g, p in zip(goals, beam)) / 25
    assert report['speaker']['maps']['l']['beam_accuracy'] == pytest.approx(alone)


@needs_corpus
def test_the_weight_sweep_scores_the_folds_validation_sentences_never_the_test_map(trained, capsys):
    follower, spoken = trained
    report = evaluate.evaluate(str(follower), 'single', 'beam', 3, ('l',), 10, speakers=str(spoken),
                               speaker_weight='sweep')
    choice = report['speaker']['maps']['l']
    valid = [e for e, _ in folds.validation(load_policy(follower).meta)]
    assert choice['validation_n'] == len(valid) > 0 and {e.map for e in valid} <= {'grid', 'jelly'}
    assert set(choice['validation']) == set(rerank.NORMS)
    assert all(list(t) == list(rerank.WEIGHTS) for t in choice['validation'].values())
    best = max(a for t in choice['validation'].values() for a in t.values())
    assert choice['validation'][choice['norm']][choice['weight']] == best
    plain = beam_search.decode(load_policy(follower), [(corpus.world(e.map), e.start, [e.tokens])
                                                       for e in valid], beam=3)
    at_zero = sum(tuple(p[-1]) == tuple(e.goal) for (_, p), e in zip(plain, valid)) / len(valid)
    assert choice['validation']['sum'][0.0] == pytest.approx(at_zero)


@needs_corpus
def test_a_speaker_of_another_fold_or_task_is_refused(trained, tmp_path, capsys):
    follower, spoken = trained
    model, vocab, meta = speaker.load(spoken)
    speaker.save(tmp_path / 'speaker-00.pt', model, 0, vocab, {**meta, 'held_out': 'grid'})
    base = ['evaluate', '--models', str(follower), '--map', 'l', '--limit', '3', '--decode', 'beam']
    assert cli.main([*base, '--speaker', str(tmp_path)]) == 1
    assert 'the speaker was trained on fold' in capsys.readouterr().err
    assert cli.main([*base[:-2], '--speaker', str(spoken)]) == 1
    assert 'needs --decode beam' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main([*base, '--speaker', str(spoken), '--speaker-weight', '1.5'])
    assert 'expected a number in [0, 1]' in capsys.readouterr().err


def paragraphs(n=8):
    """Multi-sentence examples (world, start, sentences) of map l, and their paragraphs."""
    found = folds.examples_of('multi', 'l')[:n]
    return [(corpus.world('l'), p.start, words) for p, words in found], [p for p, _ in found]


@needs_corpus
def test_a_final_hypothesis_knows_its_sentences(trained):
    policy = load_policy(trained[0])
    examples, _ = paragraphs()
    for (world, start, words), beam in zip(examples, beam_search.finals(policy, examples, beam=3)):
        seeds = [[beam_search.Hypothesis(0.0, [], [start])]]
        for tokens in words:
            seeds.append(beam_search.search_sentence(policy, world, seeds[-1], tokens, 3))
        for h in beam:
            parts = h.segments()
            assert len(parts) == len(words) and parts[0][1][0] == start
            assert [a for actions, _ in parts for a in actions] == h.actions
            assert [p for _, poses in parts for p in poses[1:]] == h.poses[1:]
            for k, (_, poses) in enumerate(parts):   # sentence k starts where a k - 1 beam ended
                assert poses[0] in {s.poses[-1] for s in seeds[k]}
            assert parts[-1][1][-1] == h.poses[-1]


@needs_corpus
def test_multi_reranking_scores_each_sentence_on_its_part_and_weight_zero_is_the_beam(trained, tmp_path):
    follower, spoken = trained
    policy, (model, vocab, _) = load_policy(follower), speaker.load(spoken)
    examples, _ = paragraphs()
    scored = decoding.scored_beams(policy, (model, vocab), examples, beam=3)
    assert rerank.chosen(scored, 0.0) == beam_search.decode(policy, examples, beam=3)
    table = worlds_table(examples)
    (world, _, words), s = examples[0], scored[0]
    for h, got in zip(s.hypotheses, s.speaker):
        parts = [([table.index(world, p) for p in poses], actions + ['stop'])
                 for actions, poses in h.segments()]
        alone = speaker.route_logp(model, vocab, table.features, parts, words)
        assert got == pytest.approx(sum(alone), abs=1e-3)
    assert s.words == sum(len(vocab.ids(t)) + 1 for t in words)
    common = ['evaluate', '--models', str(follower), '--map', 'l', '--task', 'multi', '--limit', '8',
              '--decode', 'beam', '--beam', '3']
    assert cli.main([*common, '--predictions', str(tmp_path / 'beam.jsonl')]) == 0
    assert cli.main([*common, '--speaker', str(spoken), '--predictions', str(tmp_path / 'w0.jsonl')]) == 0
    assert (tmp_path / 'beam.jsonl').read_text() == (tmp_path / 'w0.jsonl').read_text()


@needs_corpus
def test_multi_validation_is_the_folds_validation_paragraphs(trained):
    meta = load_policy(trained[0]).meta
    valid = folds.validation(meta, 'multi')
    held = {e.id.split('-')[0] for e in folds.fold_data('vdev', 'l', 0)[1]}
    assert valid and {p.id for p, _ in valid} <= held and {p.map for p, _ in valid} <= {'grid', 'jelly'}
    for p, words in valid:
        assert words == [corpus.by_id('single')[i].tokens for i in p.sentence_ids]


@needs_corpus
def test_a_swept_weight_is_stored_with_the_speaker_and_auto_uses_it_by_kind(trained, tmp_path, capsys):
    follower, trained_speaker = trained
    spoken = tmp_path / 'speaker'
    shutil.copytree(trained_speaker, spoken)
    common = ['evaluate', '--models', str(follower), '--map', 'l', '--limit', '6', '--decode', 'beam',
              '--beam', '3', '--speaker', str(spoken), '--json']
    assert cli.main([*common, '--speaker-weight', 'auto']) == 1
    assert f'has no {rerank.WEIGHT_FILE}' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main([*common, '--speaker-weight', '0.3', '--save-weight'])
    assert 'stores the choice of --speaker-weight sweep' in capsys.readouterr().err
    for task in ('single', 'multi'):
        assert cli.main([*common, '--task', task, '--speaker-weight', 'sweep', '--save-weight',
                         '--reorient', 'unknown']) == 0
    swept = {task: json.loads(line)['speaker']['maps']['l'] for task, line in
             zip(('single', 'multi'), capsys.readouterr().out.splitlines())}
    stored = json.loads((spoken / rerank.WEIGHT_FILE).read_text())
    for task, kind in rerank.TASK_KINDS.items():
        assert (stored[kind]['weight'], stored[kind]['norm']) == (swept[task]['weight'], swept[task]['norm'])
        assert stored[kind]['reorient'] == 'unknown' and stored[kind]['follower'] == str(follower)
    # auto: one sentence takes the sentence weight, a paragraph of two or more the paragraph weight
    rerank.store_weight(spoken, 'sentence', {'weight': 0.0, 'norm': 'sum'})
    rerank.store_weight(spoken, 'paragraph', {'weight': 0.9, 'norm': 'word'})
    policy = load_policy(follower)
    reranker = decoding.load_reranker(spoken, 'auto', policy.meta)
    assert reranker.weights == {'sentence': (0.0, 'sum'), 'paragraph': (0.9, 'word')}
    examples = paragraphs()[0][:4] + sentences(4)[0]
    scored = decoding.scored_beams(policy, (reranker.model, reranker.vocab), examples, beam=3)
    expected = [s.hypotheses[rerank.choose(s, *((0.9, 'word') if len(words) > 1 else (0.0, 'sum')))]
                for s, (*_, words) in zip(scored, examples)]
    assert decoding.routes(policy, examples, 3, reranker=reranker) == expected
    assert any(len(words) > 1 for *_, words in examples) and any(len(w) == 1 for *_, w in examples)
    (spoken / rerank.WEIGHT_FILE).write_text('{"sentence": {"weight": "x"}}')
    with pytest.raises(ModelError, match='malformed'):
        rerank.stored_weights(spoken)


@needs_corpus
def test_the_planner_follows_the_route_evaluate_chooses(trained, tmp_path):
    """Beam + speaker + reorientation in the planner (no ROS) give evaluate's routes, action for action."""
    follower, trained_speaker = trained
    spoken = tmp_path / 'speaker'
    shutil.copytree(trained_speaker, spoken)
    rerank.store_weight(spoken, 'sentence', {'weight': 0.5, 'norm': 'sum'})
    rerank.store_weight(spoken, 'paragraph', {'weight': 0.5, 'norm': 'sum'})
    policy = load_policy(follower)
    reranker = decoding.load_reranker(spoken, 'auto', policy.meta)
    examples = paragraphs(4)[0] + sentences(4)[0]
    for reorient in ('first', 'off'):
        loop = InProcess(policy, decode='beam', beam_width=3, reorient=reorient)
        loop.planner.reranker = reranker
        expected = decoding.routes(policy, examples, 3, [reorient == 'first'] * len(examples), reranker)
        for (world, start, words), route in zip(examples, expected):
            loop.reset(world.name, start)
            out = loop.run(json.dumps({'sentences': [' '.join(w) for w in words]}))
            assert out['status'] == 'stopped', out
            assert out['actions'] == route.actions
            assert [tuple(p.values()) for p in out['poses']] == [tuple(p) for p in route.poses]
        for override in (True, False):   # an instruction's own "reorient" wins over the parameter
            world, start, words = examples[0]
            [route] = decoding.routes(policy, [examples[0]], 3, [override], reranker)
            loop.reset(world.name, start)
            out = loop.run(json.dumps({'sentences': [' '.join(w) for w in words], 'reorient': override}))
            assert out['actions'] == route.actions
        loop.planner.close()
