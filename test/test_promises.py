"""Every promise of msg_docs/ has a test: the table test/promises.csv names them, sentence by sentence.

A sentence is promise-bearing when it says must, always, never, exactly or every (as a word, in
any case). Sentences are cut from each page with its code blocks left out: a list item and a table
row are units of their own, a table row is one sentence, other units are cut after ``.``, ``!``
or ``?`` followed by a capital, a backtick, ``*``, ``(`` or ``[`` (not after "e.g." or "i.e.").
Each row of the table is (page, sentence, tests): the sentence as it is cut, with its whitespace
collapsed, and the node ids (``test/test_x.py::test_name``) of the tests that fail when it breaks,
separated by spaces. Rows for sentences without such a word are welcome; every promise-bearing
sentence must have one. A few promise-bearing sentences state what DDS itself does, not law_nav:
their tests column is ``not law_nav's: <why>``.
"""
import ast
import csv
import re

from conftest import REPO

DOCS = REPO / 'msg_docs'
TABLE = REPO / 'test' / 'promises.csv'
PROMISE = re.compile(r'\b(must|always|never|exactly|every)\b', re.I)
SENTENCE_END = re.compile(r'(?<!\be\.g\.)(?<!\bi\.e\.)(?<=[.!?])\s+(?=[A-Z`*(\[])')
NOT_OURS = "not law_nav's: "


def units(text):
    """The paragraphs, list items and table rows of a markdown page, code blocks left out."""
    text = re.sub(r'```.*?```', '', text, flags=re.S)
    for block in re.split(r'\n\s*\n', text):
        unit = []
        for line in block.splitlines():
            if unit and re.match(r'\s*(?:[-*] |\d+\. |\|)', line):
                yield ' '.join(unit)
                unit = []
            unit.append(line.strip())
        if unit:
            yield ' '.join(unit)


def sentences(text):
    """The sentences of a markdown page (headings and table rules left out), whitespace collapsed."""
    for unit in units(text):
        unit = ' '.join(unit.split())
        if unit.startswith('#') or re.fullmatch(r'\|[-| :]+\|', unit):
            continue
        yield from [unit] if unit.startswith('|') else SENTENCE_END.split(unit)


def documented():
    """{(page, sentence)} of every sentence of msg_docs/, and those that are promise-bearing."""
    every = {(p.name, s) for p in sorted(DOCS.glob('*.md')) for s in sentences(p.read_text())}
    return every, {(page, s) for page, s in every if PROMISE.search(s)}


def table():
    with open(TABLE, newline='') as f:
        return [(row['page'], ' '.join(row['sentence'].split()), row['tests']) for row in csv.DictReader(f)]


def defined(node_id):
    """Whether ``test/test_x.py::test_name`` is a test function of that module."""
    path, _, name = node_id.partition('::')
    module = REPO / path
    return module.is_file() and name in {f.name for f in ast.parse(module.read_text()).body
                                         if isinstance(f, ast.FunctionDef) and f.name.startswith('test_')}


def test_every_promise_of_msg_docs_names_tests_that_exist():
    every, promises = documented()
    rows = table()
    listed = {(page, s) for page, s, _ in rows}
    assert sorted(promises - listed) == [], 'promise-bearing sentences without a row in test/promises.csv'
    assert sorted(listed - every) == [], 'rows of test/promises.csv whose sentence is not in msg_docs/'
    assert len(listed) == len(rows), 'a sentence with two rows'
    for page, sentence, tests in rows:
        if tests.startswith(NOT_OURS):
            assert tests[len(NOT_OURS):].strip() and PROMISE.search(sentence), (page, sentence)
            continue
        missing = [t for t in tests.split() if not defined(t)]
        assert tests.split() and not missing, (page, sentence, missing)


def test_sentences_are_cut_as_documented():
    page = ('Intro, e.g. `a`. Then *b* always. Not split: x.y\n\n- item one. Item two\n'
            '- item three\n\n| `k` | a. B |\n|---|---|\n\n```\nnever in code\n```\n# Every heading\n')
    assert list(sentences(page)) == ['Intro, e.g. `a`.', 'Then *b* always.', 'Not split: x.y', '- item one.',
                                     'Item two', '- item three', '| `k` | a. B |']
