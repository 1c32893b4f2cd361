"""The shipped speakers (models/vdev-speaker, vdev-zh-speaker) load and belong to their followers' folds."""
from pathlib import Path

import pytest

from law_nav import rerank, speaker
from law_nav.checkpoint import load_policy
from law_nav.corpus import MAPS

MODELS = Path(__file__).resolve().parents[1] / 'models'


@pytest.mark.skipif(not (MODELS / 'vdev-speaker').is_dir(), reason='no shipped speakers')
@pytest.mark.parametrize('followers, lang', [('vdev', 'en'), ('vdev-zh', 'zh')])
@pytest.mark.parametrize('held_out', MAPS)
def test_each_shipped_speaker_is_of_its_followers_fold(held_out, followers, lang):
    spoken, vocab, meta = speaker.load(MODELS / f'{followers}-speaker' / held_out)
    follower = load_policy(MODELS / followers / held_out, members=1)
    rerank.same_fold(follower.meta, meta)                      # raises for another fold
    assert meta['held_out'] == held_out and spoken.members == 2 and len(vocab) > 100
    assert meta.get('lang', 'en') == follower.lang == lang
    other = next(m for m in MAPS if m != held_out)
    with pytest.raises(Exception, match='trained on fold'):
        rerank.same_fold(load_policy(MODELS / followers / other, members=1).meta, meta)
    english = MODELS / 'vdev' / held_out
    if lang != 'en':                                           # same fold, another language: refused
        with pytest.raises(Exception, match='trained on fold'):
            rerank.same_fold(load_policy(english, members=1).meta, meta)
