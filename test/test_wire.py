"""msg_docs/ against law_nav.wire and the sim's payloads: every documented key exists, every
emitted key is documented, and what wire builds parses back."""
import json
import re

import pytest
from conftest import REPO

from law_nav import wire
from law_nav.corpus import split_sentences
from law_nav_sim.episode import Episodes

DOCS = REPO / 'msg_docs'


def documented_keys(page):
    """The keys of a page's first key table (rows that start with `name`, "`a`, `b`" rows too)."""
    text = (DOCS / page).read_text()
    table = text[text.index('| key | type | meaning |'):]
    table = table[:table.index('\n\n')]
    return {k for row in re.findall(r'^\| ([^|]+) \|', table, re.M) for k in re.findall(r'`(\w+)`', row)}


def test_the_instruction_page_documents_wire_instruction():
    assert documented_keys('instruction.md') == set(wire.INSTRUCTION_KEYS)
    for sent in ('go forward. turn left', ['go forward', 'turn left']):
        data = wire.instruction(sent, 'x1', 7)
        assert set(json.loads(data)) <= set(wire.INSTRUCTION_KEYS)
        found, problem = wire.parse_instruction(data, split_sentences)
        assert problem == '' and (found['id'], found['min_seq']) == ('x1', 7)
        assert found['sentences'] == ['go forward', 'turn left'] and found['reorient'] is None
    for reorient in (True, False):
        data = wire.instruction('go', 'x2', reorient=reorient)
        found, problem = wire.parse_instruction(data, split_sentences)
        assert problem == '' and found['reorient'] is reorient
    for bad in ('1', '"yes"', 'null'):
        found, problem = wire.parse_instruction(f'{{"text": "go", "reorient": {bad}}}', split_sentences)
        assert (problem == '') == (bad == 'null'), bad
        assert bad == 'null' or problem == 'a JSON instruction\'s "reorient" must be true or false'


def test_the_outcome_page_documents_wire_outcome():
    out = wire.outcome('1', 'go', 'stopped', 'why', [], [{'x': 0, 'y': 0, 'heading': 90}], 3, 1, 0)
    assert tuple(out) == wire.OUTCOME_KEYS and out['final_pose'] == {'x': 0, 'y': 0, 'heading': 90}
    assert documented_keys('outcome.md') == set(wire.OUTCOME_KEYS) | set(wire.OUTCOME_OPTIONAL)


def test_the_episode_page_documents_wire_episode():
    config = {'task': 'single', 'models': 'models/vdev', 'decode': 'beam', 'beam': 10,
              'paragraph_start': None, 'lang': 'en', 'heading': 'h+90', 'reorient': 'unknown',
              'speaker': 'models/vdev-speaker', 'speaker_weight': 'auto'}
    pose = {'x': 1, 'y': 2, 'heading': 0}
    ep = wire.episode(config, '12-3', 'grid', pose, pose, ['go'], ['12-3'], '12-3@r', 'models/vdev/grid',
                      1, 2)
    assert set(ep) == set(wire.EPISODE_KEYS) == documented_keys('episode.md')
    assert wire.missing(ep, wire.EPISODE_KEYS) == [] and wire.missing({}, ('id',)) == ['id']
    assert wire.parse(json.dumps(ep)) == ep


@pytest.mark.parametrize('data', ['[]', '3', 'null', 'not json'])
def test_parse_refuses_what_is_not_a_json_object(data):
    with pytest.raises(ValueError):
        wire.parse(data)


def test_the_sim_pages_document_what_the_sim_publishes():
    episodes = Episodes()
    first = episodes.reset('demo', [0, 0, 90])
    assert documented_keys('observation.md') == set(first)
    episodes.act('forward')
    _, summary = episodes.act('stop')
    assert documented_keys('episode_end.md') == set(summary)


@pytest.mark.parametrize('min_seq', [True, False, 2.5, 3.0, '3', None, [3], {'seq': 3}])
def test_a_min_seq_that_is_not_an_integer_is_refused(min_seq):
    data = json.dumps({'id': 'm', 'text': 'go', 'min_seq': min_seq})
    found, problem = wire.parse_instruction(data, split_sentences)
    assert problem == 'a JSON instruction\'s "min_seq" must be an integer'
    assert found['min_seq'] == 0


@pytest.mark.parametrize('min_seq', [0, 1, 7, 10 ** 12])
def test_an_integer_min_seq_is_kept(min_seq):
    found, problem = wire.parse_instruction(json.dumps({'text': 'go', 'min_seq': min_seq}), split_sentences)
    assert (problem, found['min_seq']) == ('', min_seq) and type(found['min_seq']) is int
