"""``law-nav train --words chargram``: word vectors that add hashed character n-grams (issue 11).

A word's vector is its embedding (``<unk>``'s if unseen) plus the mean of its n-grams' rows, so a
misspelling the training maps never had still reaches the model through its characters.
"""
import json
import os
import subprocess
import sys
from queue import Queue

import pytest
import torch
from conftest import REPO, needs_corpus

from law_nav import ablations, beam_search, cli, greedy
from law_nav.batch import Data, Table
from law_nav.checkpoint import FORMAT, load_member, load_policy, save_member
from law_nav.corpus import tokenize
from law_nav.folds import fold_data
from law_nav.model import LAW, Config
from law_nav.planner.settings import Settings
from law_nav.planner.worker import Planner
from law_nav.policy import Policy, Vocabulary, char_ngrams, fnv1a
from law_nav.report.measure import recipe_differences
from law_nav.train import initial_member
from law_nav_sim.episode import Episodes
from law_nav_sim.world import Pose, load_world

TINY = ['--protocol', 'vdev', '--held-out', 'l', '--limit', '200', '--hidden', '8', '--emb', '8',
        '--members', '2', '--epochs', '1', '--quiet']
WORDS = ['go', 'forward', 'turn', 'left', 'hallway']


@pytest.fixture(scope='module')
def chargram(tmp_path_factory):
    """A 2-member chargram model trained by ``law-nav train`` on 200 sentences (map l held out)."""
    out = tmp_path_factory.mktemp('chargram') / 'l'
    assert cli.main(['train', *TINY, '--words', 'chargram', '--buckets', '512', '--out', str(out)]) == 0
    return out


def test_fnv1a_is_the_published_hash():
    assert [fnv1a(b''), fnv1a(b'a'), fnv1a(b'foobar')] == [0x811c9dc5, 0xe40c292c, 0xbf9cf968]


def test_the_ngrams_of_a_word_are_its_3_to_5_grams_with_boundaries():
    assert char_ngrams('ab', 97) == [1 + fnv1a(g.encode()) % 97 for g in ('<ab', 'ab>', '<ab>')]
    assert len(char_ngrams('hallway', 8192)) == 7 + 6 + 5            # '<hallway>' has 9 characters
    assert all(1 <= g <= 3 for g in char_ngrams('interseciton', 3))


def test_ngram_ids_do_not_depend_on_the_process():
    code = 'from law_nav.policy import char_ngrams; print(char_ngrams("hallway", 8192))'
    seen = {subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True,
                           cwd=REPO, env={**os.environ, 'PYTHONHASHSEED': seed}).stdout
            for seed in ('1', '2')}
    assert seen == {f'{char_ngrams("hallway", 8192)}\n'}


def test_a_token_is_its_word_id_and_ngram_ids():
    vocab = Vocabulary(WORDS, buckets=64)
    assert vocab.ids(['go', 'halway']) == [[2, *char_ngrams('go', 64)], [1, *char_ngrams('halway', 64)]]
    assert vocab.ids([]) == [[1]]
    ids = vocab.tensor([vocab.ids(['go']), vocab.ids(['turn', 'left'])])
    G = len(char_ngrams('turn', 64))                         # the longest word has the most n-grams
    assert ids.shape == (2, 2, 1 + G) and ids[0, 1].eq(0).all() and ids[0, 0, 1 + 4:].eq(0).all()
    assert Vocabulary(WORDS).ids(['go', 'halway']) == [2, 1]   # without buckets: plain ids, as ever


def test_the_config_rejects_buckets_that_do_not_fit_the_word_vectors():
    for words, buckets in (('chargram', 0), ('embedding', 16), ('letters', 0)):
        with pytest.raises(ValueError):
            Config(vocab_size=4, words=words, buckets=buckets)


def test_chargram_draws_the_other_weights_as_embedding_does():
    plain = initial_member(Config(vocab_size=9, emb=8, hidden=8), seed=3)
    chars = initial_member(Config(vocab_size=9, emb=8, hidden=8, words='chargram', buckets=32), seed=3)
    assert set(chars) - set(plain) == {'grams'} and chars['grams'].shape == (1, 32, 8)
    assert all(torch.equal(plain[k], chars[k]) for k in plain)


def test_a_checkpoint_from_before_the_option_loads_and_decodes_as_before(tmp_path):
    """A member file whose config has no ``words``/``buckets`` (every shipped one) is embedding."""
    torch.manual_seed(0)
    model = LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=8), 2)
    for m in range(2):
        save_member(tmp_path / f'member-{m:02d}.pt', model, m, Vocabulary(WORDS), int8=False)
        blob = torch.load(tmp_path / f'member-{m:02d}.pt', weights_only=True)
        for key in ('words', 'buckets'):
            del blob['config'][key]
        assert blob['format'] == FORMAT
        torch.save(blob, tmp_path / f'member-{m:02d}.pt')
    policy = load_policy(tmp_path)
    assert (policy.model.config.words, policy.vocab.buckets) == ('embedding', 0)
    tokens = ['go', 'halway', 'left']
    old = torch.tensor([[WORDS.index('go') + 2, 1, WORDS.index('left') + 2]])   # ids as ever
    expected = policy.model.encode(old.expand(2, 1, 3), torch.tensor([[3], [3]]))
    assert torch.equal(policy.encode(tokens).memory.values, expected.values)
    # unseen words are all <unk>: two misspellings read the same
    assert torch.equal(policy.encode(['go', 'halway']).memory.values,
                       policy.encode(['go', 'qzxjvk']).memory.values)


def test_an_option_newer_than_a_fold_record_is_no_recipe_difference(tmp_path):
    """A fold trained before --words existed has no 'words' in its options: that is the default."""
    old = {'protocol': 'vdev', 'held_out': 'l', 'members': 10, 'dropout': 0.5}
    (tmp_path / 'vdev' / 'l').mkdir(parents=True)
    (tmp_path / 'vdev' / 'l' / 'fold.json').write_text(json.dumps({'options': old, 'members': []}))
    ablation = ablations.ABLATIONS[1]
    mine = ablations.folder(tmp_path, ablation) / 'l'
    mine.mkdir(parents=True)
    new = {**old, **dict(ablation.switches), 'members': 4, 'words': 'embedding', 'buckets': 8192}
    (mine / 'fold.json').write_text(json.dumps({'options': new, 'members': []}))
    assert recipe_differences(tmp_path, ablation, 'l') == {}
    (mine / 'fold.json').write_text(json.dumps({'options': {**new, 'words': 'chargram'}, 'members': []}))
    assert recipe_differences(tmp_path, ablation, 'l') == {'words': 'chargram'}


def test_a_policy_refuses_a_vocabulary_without_the_models_buckets():
    model = LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=8, words='chargram', buckets=16))
    with pytest.raises(ValueError, match='buckets'):
        Policy(model, Vocabulary(WORDS))


@needs_corpus
def test_word_dropout_replaces_only_the_word_id():
    train_set = fold_data('vdev', 'l', 0)[0][:20]
    vocab = Vocabulary.build((e.tokens for e in train_set), buckets=128)
    data = Data(train_set, vocab, Table())
    assert data.tokens.dim() == 3
    index = torch.arange(8).view(2, 4)
    gens = [torch.Generator().manual_seed(m) for m in range(2)]
    kept, _, _, _ = data.batch(index)
    dropped, lengths, _, _ = data.batch(index, unk_rate=1.0, generators=gens)
    real = torch.arange(kept.shape[2]) < lengths[..., None]
    assert dropped[..., 0][real].eq(1).all() and kept[..., 0][real].gt(1).all()
    assert torch.equal(dropped[..., 1:], kept[..., 1:]) and dropped[..., 1:][real].gt(0).any()


@needs_corpus
def test_the_option_round_trips_through_the_checkpoint(chargram):
    config, words, state, meta = load_member(chargram / 'member-00.pt')
    assert (config.words, config.buckets, meta['options']['words']) == ('chargram', 512, 'chargram')
    assert state['grams'].shape == (1, 512, 8)
    policy = load_policy(chargram)
    assert policy.vocab.buckets == 512 and policy.vocab.words[2:] == words
    assert policy.vocab.ids([words[0]]) == [[2, *char_ngrams(words[0], 512)]]


@needs_corpus
def test_an_unseen_misspelling_reads_as_its_characters(chargram):
    policy = load_policy(chargram)
    vocab, model = policy.vocab, policy.model
    word = next(w for w in vocab.words[2:] if len(w) >= 6 and w.isalpha())
    typo = word[:2] + word[3:]                                  # one letter dropped
    assert typo not in vocab.index and 'qzxjvk' not in vocab.index
    ids = vocab.tensor([vocab.ids([word, typo, 'qzxjvk'])])
    with torch.no_grad():
        x = model.word_vectors(ids.expand(model.members, *ids.shape))[:, 0]   # (M, 3, emb)
        embedded = model.embed[:, [vocab.index[word], 1, 1]]                 # E w_j: <unk> twice
    assert not torch.allclose(x[:, 1], embedded[:, 1]) and not torch.allclose(x[:, 1], x[:, 2])
    grams = x - embedded                                   # the n-gram part: shared n-grams, close
    close = torch.cosine_similarity(grams[:, 1], grams[:, 0], -1)
    far = torch.cosine_similarity(grams[:, 2], grams[:, 0], -1)
    assert (close > far + 0.2).all(), (word, typo, close, far)
    # through the policy (what the decoders and the planner call), the two unseen words differ
    assert not torch.allclose(policy.encode(['go', typo]).memory.values,
                              policy.encode(['go', 'qzxjvk']).memory.values)


@needs_corpus
def test_evaluate_decodes_a_chargram_model(chargram, capsys):
    for decode in (['--decode', 'greedy'], ['--decode', 'beam', '--beam', '2']):
        capsys.readouterr()
        assert cli.main(['evaluate', '--models', str(chargram.parent), '--map', 'l', '--limit', '6',
                         '--task', 'single', *decode, '--json']) == 0
        report = json.loads(capsys.readouterr().out)
        assert report['n'] == 6 and 0 <= report['accuracy'] <= 1


@needs_corpus
@pytest.mark.parametrize('decode', ['greedy', 'beam'])
def test_the_planner_reads_misspellings_with_a_chargram_model(chargram, decode):
    policy = load_policy(chargram)
    sim, outcomes, sent = Episodes(), Queue(), []

    def act(action):
        sent.append(action)
        planner.observe(sim.act(action)[0])

    planner = Planner(policy, Settings(decode=decode, beam_width=2, reorient='off'), act, outcomes.put)
    try:
        text, start = 'go forwrd to the end of the halway', (0, 0, 90)
        planner.observe(sim.reset('demo', list(start)))
        planner.instruct(text)
        out = outcomes.get(timeout=120)
    finally:
        planner.close()
    tokens = tokenize(text)
    follow = greedy.follow if decode == 'greedy' else \
        lambda *a: beam_search.follow(*a, beam=2)
    assert out['actions'] == follow(policy, load_world('demo'), Pose(*start), [tokens])[0]
    assert "'forwrd'" in out['reason'] and "'halway'" in out['reason']   # still named unknown
