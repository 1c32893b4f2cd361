import json
import subprocess

import pytest
from conftest import REPO, needs_corpus
from helpers.processes import LAW_NAV

from law_nav import corpus
from law_nav_sim.world import MIRROR, Pose

pytestmark = needs_corpus


def test_counts_and_segmentation():
    single, paragraphs = corpus.load_single(), corpus.load_paragraphs()
    assert (len(single), len(paragraphs)) == (3237, 706)
    assert sum(not p.sentence_ids for p in paragraphs) == 4
    by_id = {s.id: s for s in single}
    for p in paragraphs:
        assert all(by_id[i].id.split('-')[0] == p.id for i in p.sentence_ids)
    assert {e.map for e in single} == {'grid', 'jelly', 'l'}


def test_examples_are_typed():
    e = corpus.load_single()[0]
    assert e.tokens == corpus.tokenize(e.text) and all(t == t.lower() for t in e.tokens)
    assert isinstance(e.start, Pose) and e.path[0] == e.start and e.goal == e.path[-1]
    assert e.actions[-1] == 'stop' and len(e.actions) == len(e.path)


def test_start_heading_policies():
    raw = [(3, 5, -1), (3, 5, 180), (3, 6, 180)]
    assert corpus.resolve_start(raw) == [Pose(3, 5, 90), Pose(3, 5, 180), Pose(3, 6, 180)]
    assert corpus.actions_from_path(corpus.resolve_start(raw)) == ['right', 'forward', 'stop']
    assert corpus.resolve_start(raw, 'drop') == [Pose(3, 5, 180), Pose(3, 6, 180)]
    assert corpus.resolve_start(raw, 'zero')[:3] == [Pose(3, 5, 0), Pose(3, 5, 90),
                                                     Pose(3, 5, 180)]
    assert corpus.resolve_start([(3, 5, 90)], 'zero') == [Pose(3, 5, 90)]
    with pytest.raises(ValueError):
        corpus.resolve_start(raw, 'random')
    # every paragraph path starts at heading -1: with the default policy each one that moves at
    # all begins with one right turn; 3 paths are a single pose (just ``stop``), 807 is broken
    first = [p.actions[0] if p.actions else None for p in corpus.load_paragraphs()]
    assert (first.count('right'), first.count('stop'), first.count(None)) == (702, 3, 1)


def test_replay_command_reports_only_the_known_bad_examples():
    out = subprocess.run([*LAW_NAV, 'replay', '--json'], cwd=REPO,
                         capture_output=True, text=True, timeout=300, check=True).stdout
    report = json.loads(out)
    assert {k: (r['pass'], r['fail'], r['failures']) for k, r in report.items()} == {
        'single': (3236, 1, ['1286-6']), 'paragraph': (705, 1, ['807'])}


def test_mirrored_examples_replay_on_the_mirrored_maps():
    single = [e for e in corpus.load_single() if e.actions is not None]
    swap = {'left': 'right', 'right': 'left'}
    for e in single:
        m = corpus.mirror(e)
        assert m.map == e.map + MIRROR and corpus.replay(m) == ''
        assert m.tokens == [swap.get(t, t) for t in e.tokens]
        assert m.actions == [swap.get(a, a) for a in e.actions]   # a first right turn becomes left
    e = next(e for e in single if e.text.startswith('Turn left'))
    assert corpus.mirror(e).text.startswith('Turn right')


def test_the_mandarin_corpus_has_the_english_ids_maps_paths_and_segmentation():
    for load in (corpus.load_single, corpus.load_paragraphs):
        en, zh = load(), load(lang='zh')
        assert [(e.id, e.map, e.raw_path, e.path, e.actions, e.sentence_ids) for e in en] == \
            [(e.id, e.map, e.raw_path, e.path, e.actions, e.sentence_ids) for e in zh]
        assert all(e.lang == 'zh' and e.tokens == corpus.tokenize_zh(e.text) for e in zh)
    # Paragraph_Mandarin.xml leaves five paragraph texts empty: the four without sentences and 274
    # (whose sentences start at 3); the sentences themselves are all translated
    assert [p.id for p in corpus.load_paragraphs(lang='zh') if not p.tokens] == ['274', '418', '935', '1247',
                                                                                 '1385']
    assert all(e.tokens for e in corpus.load_single(lang='zh'))
    first = corpus.load_single(lang='zh')[0]
    assert (first.id, first.text, first.tokens) == ('2-1', '面对八边形地毯', list('面对八边形地毯'))
    with pytest.raises(ValueError, match='unknown language'):
        corpus.load_single(lang='fr')


def test_one_mandarin_splitter_for_the_planner_and_the_corpus():
    assert corpus.split_sentences_zh('左转。往前走两段！到了吗？停；\n面对沙发. ') == \
        ['左转', '往前走两段', '到了吗', '停', '面对沙发']
    assert corpus.language('zh').split_sentences is corpus.split_sentences_zh
    assert corpus.language('en').split_sentences is corpus.split_sentences
    # Paragraph_Mandarin.xml ends its sentences with '.': the splitter finds the gold segmentation
    # of 687 of the 702 segmented paragraphs (English: 679, with position labels dropped)
    for lang, agree in (('zh', 687), ('en', 679)):
        split = corpus.language(lang).split_sentences
        assert sum(len(split(p.text)) == len(p.sentence_ids) for p in corpus.load_paragraphs(lang=lang)
                   if p.sentence_ids) == agree


def test_mandarin_mirror_images_swap_left_and_right_characters():
    single = [e for e in corpus.load_single(lang='zh') if e.actions is not None]
    for e in single:
        m = corpus.mirror(e)
        assert m.map == e.map + MIRROR and corpus.replay(m) == '' and m.lang == 'zh'
        assert m.tokens == [{'左': '右', '右': '左'}.get(t, t) for t in e.tokens]
    e = next(e for e in single if e.text == '左转')
    assert corpus.mirror(e).text == '右转'


def test_splitter_drops_position_labels_unless_nothing_else_is_left():
    assert corpus.split_sentences('Turn left. Go to the chair. This is position 4.') == [
        'Turn left', 'Go to the chair']
    assert corpus.split_sentences('go forward\nthis is p-3') == ['go forward']
    assert corpus.split_sentences('This is 2.') == ['This is 2']
    assert corpus.split_sentences('This is the blue hall.') == ['This is the blue hall']


@needs_corpus
def test_splitter_agrees_with_the_corpus_segmentation():
    sentences = corpus.by_id('single')
    paragraphs = [p for p in corpus.load_paragraphs() if p.sentence_ids]
    same = sum([sentences[i].tokens for i in p.sentence_ids] ==
               [corpus.tokenize(s) for s in corpus.split_sentences(p.text)] for p in paragraphs)
    assert len(paragraphs) == 702 and same == 679     # 450 before position labels were dropped
