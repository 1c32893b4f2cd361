"""Model files: int8 round trip, loading a folder, and clear errors for bad files."""
import pytest
import torch

from law_nav.checkpoint import ModelError, folder_lang, load_member, load_policy, save_member
from law_nav.model import LAW, Config
from law_nav.policy import Vocabulary
from law_nav.weights import dequantize, quantize

WORDS = ['go', 'left', 'right']


def saved(tmp_path, members=2, **switches):
    torch.manual_seed(0)
    model = LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=8, **switches), members)
    for m in range(members):
        save_member(tmp_path / f'member-{m:02d}.pt', model, m, Vocabulary(WORDS), {'epoch': m})
    return model


def test_quantize_error_is_small():
    w = torch.randn(1, 50, 40)
    err = (dequantize(quantize(w)) - w).abs().max(-2).values
    assert torch.all(err <= w.abs().amax(-2) / 254 + 1e-3)


def test_round_trip(tmp_path):
    for head in ('paper', 'view'):
        check_round_trip(tmp_path / head, head=head)


def check_round_trip(tmp_path, **switches):
    tmp_path.mkdir()
    model = saved(tmp_path, **switches)
    config, words, state, meta = load_member(tmp_path / 'member-01.pt')
    assert config == model.config and words == WORDS and meta == {'epoch': 1}
    policy = load_policy(tmp_path)
    assert policy.model.members == 2 and policy.vocab.words[2:] == WORDS
    for k, v in model.state_dict().items():
        assert torch.allclose(policy.model.state_dict()[k], v, atol=0.01)
    assert load_policy(tmp_path, members=1).model.members == 1


def test_missing_folder_and_file(tmp_path):
    with pytest.raises(ModelError, match='no member'):
        load_policy(tmp_path)
    with pytest.raises(ModelError, match='not found'):
        load_member(tmp_path / 'member-00.pt')


def test_truncated_file(tmp_path):
    saved(tmp_path)
    blob = (tmp_path / 'member-00.pt').read_bytes()
    (tmp_path / 'member-00.pt').write_bytes(blob[:len(blob) // 2])
    with pytest.raises(ModelError, match='not a law_nav model'):
        load_policy(tmp_path)


def test_foreign_files(tmp_path):
    torch.save({'weights': torch.zeros(3)}, tmp_path / 'member-00.pt')
    with pytest.raises(ModelError, match='expected format'):
        load_policy(tmp_path)
    (tmp_path / 'member-00.pt').write_bytes(b'not a model at all')
    with pytest.raises(ModelError, match='not a law_nav model'):
        load_policy(tmp_path)


def test_members_must_agree(tmp_path):
    saved(tmp_path)
    other = LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=4), 1)
    save_member(tmp_path / 'member-05.pt', other, 0, Vocabulary(WORDS))
    with pytest.raises(ModelError, match='differ'):
        load_policy(tmp_path)


def test_the_language_is_the_members_and_english_for_files_without_one(tmp_path):
    saved(tmp_path)
    assert load_policy(tmp_path).lang == 'en' and folder_lang(tmp_path) == 'en'   # no 'lang' in meta
    model = LAW(Config(vocab_size=len(WORDS) + 2, emb=8, hidden=8), 1)
    (tmp_path / 'zh').mkdir()
    save_member(tmp_path / 'zh' / 'member-00.pt', model, 0, Vocabulary(WORDS), {'lang': 'zh'})
    assert load_policy(tmp_path / 'zh').lang == 'zh' and folder_lang(tmp_path / 'zh') == 'zh'
    save_member(tmp_path / 'member-02.pt', model, 0, Vocabulary(WORDS), {'lang': 'zh'})
    with pytest.raises(ModelError, match='differ in instruction language'):
        load_policy(tmp_path)
