"""The shipped speakers (models/vdev-speaker) load and belong to the shipped vDev followers' folds."""
from pathlib import Path

import pytest

from law_nav import rerank, speaker
from law_nav.checkpoint import load_policy
from law_nav.corpus import MAPS

MODELS = Path(__file__).resolve().parents[1] / 'models'


@pytest.mark.skipif(not (MODELS / 'vdev-speaker').is_dir(), reason='no shipped speakers')
@pytest.mark.parametrize('held_out', MAPS)
def test_each_shipped_speaker_is_of_its_followers_fold(held_out):
    spoken, vocab, meta = speaker.load(MODELS / 'vdev-speaker' / held_out)
    follower = load_policy(MODELS / 'vdev' / held_out, members=1)
    rerank.same_fold(follower.meta, meta)                      # raises for another fold
    assert meta['held_out'] == held_out and spoken.members == 2 and len(vocab) > 100
    other = next(m for m in MAPS if m != held_out)
    with pytest.raises(Exception, match='trained on fold'):
        rerank.same_fold(load_policy(MODELS / 'vdev' / other, members=1).meta, meta)
