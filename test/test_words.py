"""How an instruction's text becomes words (msg_docs/instruction.md), in the corpus and in the planner.

English words are lower-cased letters, digits, apostrophes and hyphens; everything else is ignored.
Mandarin text is one word per Chinese character, runs of Latin letters and digits kept whole.
"""
from helpers.loop import InProcess
from helpers.models import walker

from law_nav import corpus
from law_nav.checkpoint import load_policy


def test_english_words_keep_their_apostrophes_and_hyphens():
    assert corpus.tokenize("Don't pass the T-intersection; go 2 blocks to O'Neil's blue-tiled hall!") == \
        ["don't", 'pass', 'the', 't-intersection', 'go', '2', 'blocks', 'to', "o'neil's", 'blue-tiled',
         'hall']
    assert corpus.tokenize("walk -- ' to the -' sofa") == ['walk', 'to', 'the', 'sofa']   # no letters


def test_the_planner_reads_words_with_apostrophes_and_hyphens_whole():
    """The walker model knows neither word: the outcome names them as they were written."""
    loop = InProcess(load_policy(walker()))
    loop.reset('demo', [0, 0, 90])
    out = loop.run("Don't stop, go to the T-intersection.")
    assert out['reason'] == "stopped after 3 actions (1 sentence); 3 words unknown to the model: " \
        "\"don't\", 'stop', 't-intersection'"
    loop.planner.close()


def test_mandarin_tokens_are_characters_with_latin_words_and_digits_kept():
    assert corpus.tokenize_zh('在T形路口左转，走到位置7') == \
        ['在', 't', '形', '路', '口', '左', '转', '走', '到', '位', '置', '7']
    assert corpus.tokenize_zh('走１２步 to the Sofa！') == ['走', '12', '步', 'to', 'the', 'sofa']
    assert corpus.tokenize_zh('。！？，、 ...') == []
