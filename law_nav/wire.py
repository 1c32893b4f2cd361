"""Every JSON payload on the law_nav graph, defined once: built, parsed and checked here.

``/instruction`` (plain text, or JSON: ``parse_instruction``, ``instruction``), ``/outcome``
(``outcome``) and ``/episode`` (``episode``, from ``law-nav record``) are law_nav's; the keys of
each are ``*_KEYS`` and ``msg_docs/`` documents exactly those (``test/test_wire.py``). The sim's own
payloads, ``/observation`` and ``/episode_end``, are built by ``law_nav_sim.episode`` (the sim never
imports law_nav), and checked by ``law_nav_sim.episode.observation_problem``.
"""
import json
import re

AUTO_ID = 'auto-'    # prefix of the ids the planner gives instructions that have none
# ECMA-48 escape sequences (colours, cursor moves, titles): CSI (ESC [ or 0x9b ... final byte),
# OSC (ESC ] ... BEL or ESC \), and the two-character ESC ones. Their letters are not words.
TERMINAL_ESCAPE = re.compile(r'(?:\x1b\[|\x9b)[0-?]*[ -/]*[@-~]?'
                             r'|\x1b\][^\x07\x1b]*(?:\x07|\x1b\\)?'
                             r'|\x1b[ -~]?')
INSTRUCTION_KEYS = ('id', 'text', 'sentences', 'min_seq', 'reorient')
OUTCOME_KEYS = ('id', 'text', 'status', 'reason', 'actions', 'poses', 'final_pose', 'final_seq',
                'sentences', 'replans')
OUTCOME_OPTIONAL = ('attention',)   # only with the planner's ``attention`` parameter
STATUSES = ('stopped', 'max_steps', 'timeout', 'rejected', 'preempted')
FINISHED = ('stopped', 'max_steps')   # an outcome that ran to its end (scored like evaluate)
EPISODE_KEYS = ('id', 'task', 'map', 'start', 'goal', 'sentences', 'sentence_ids', 'instruction_id',
                'models', 'paragraph_start', 'model', 'lang', 'decode', 'beam', 'heading', 'reorient',
                'speaker', 'speaker_weight', 'index', 'total')


def strip_terminal_codes(text):
    """``text`` without terminal escape sequences (ESC [ 0 m ...), whose letters would be words."""
    return TERMINAL_ESCAPE.sub(' ', text)


def parse_instruction(data, split):
    """Return ({id, text, sentences, min_seq, reorient}, problem) for the data of one /instruction message.

    The data is the instruction text, or a JSON object with "text" (a string) or "sentences" (a
    list of strings, followed as given, not split again), and optionally "id" (a string or an
    integer), "min_seq" (an integer) and "reorient" (a boolean; None when absent: the planner's
    ``reorient`` parameter decides). Data that starts with ``{`` or ``[`` must be such an
    object. Without an id, ``id`` is None (the planner gives it an automatic one). Terminal
    escape sequences are removed from the text. Texts are cut into sentences by ``split`` (the
    model language's splitter).
    """
    text = strip_terminal_codes(data)
    job = {'id': None, 'text': text, 'sentences': split(text), 'min_seq': 0, 'reorient': None}
    if not data.lstrip().startswith(('{', '[')):
        return job, ''
    try:
        message = json.loads(data)
    except ValueError as e:
        return job, f'not valid JSON ({e}): data that starts with {{ or [ must be a JSON object'
    if not isinstance(message, dict):
        return job, f'a JSON instruction must be an object, not a {type(message).__name__}'
    ident, min_seq = message.get('id'), message.get('min_seq', 0)
    if ident is not None and (isinstance(ident, bool) or not isinstance(ident, (str, int))):
        return job, 'a JSON instruction\'s "id" must be a string or an integer'
    if isinstance(ident, str) and ident.startswith(AUTO_ID):
        return job, f'a JSON instruction\'s "id" must not start with {AUTO_ID!r}: the planner ' \
            'numbers instructions without an id that way'
    job['id'] = None if ident is None else str(ident)
    if isinstance(min_seq, bool) or not isinstance(min_seq, int):
        return job, 'a JSON instruction\'s "min_seq" must be an integer'
    job['min_seq'] = min_seq
    if not isinstance(reorient := message.get('reorient'), (bool, type(None))):
        return job, 'a JSON instruction\'s "reorient" must be true or false'
    job['reorient'] = reorient
    text, sentences = message.get('text'), message.get('sentences')
    if isinstance(sentences, list) and all(isinstance(t, str) for t in sentences) and text is None:
        sentences = [strip_terminal_codes(t) for t in sentences]
        job['text'], job['sentences'] = '\n'.join(sentences), sentences
    elif isinstance(text, str) and sentences is None:
        text = strip_terminal_codes(text)
        job['text'], job['sentences'] = text, split(text)
    else:
        return job, 'a JSON instruction needs "text" (a string) or "sentences" (a list of strings)'
    return job, ''


def instruction(instruction, ident, min_seq=None, reorient=None):
    """The JSON data of an /instruction: a text (split by the planner) or a list of sentences."""
    message = {'id': ident, 'text' if isinstance(instruction, str) else 'sentences': instruction}
    if min_seq is not None:
        message['min_seq'] = min_seq
    if reorient is not None:
        message['reorient'] = reorient
    return json.dumps(message)


def outcome(ident, text, status, reason, actions, poses, seq, sentences, replans):
    """The /outcome dict of one instruction (``msg_docs/outcome.md``)."""
    return {'id': ident, 'text': text, 'status': status, 'reason': reason,
            'actions': actions, 'poses': poses,
            'final_pose': poses[-1] if poses else None, 'final_seq': seq,
            'sentences': sentences, 'replans': replans}


def episode(config, ident, example_map, start, goal, sentences, sentence_ids, instruction_id, model,
            index, total):
    """The /episode dict of one recorded example (``msg_docs/episode.md``).

    ``config`` holds the run's task, models, paragraph_start, lang, decode, beam, heading, reorient,
    speaker and speaker_weight.
    """
    return {**config, 'id': ident, 'map': example_map, 'model': model, 'start': start, 'goal': goal,
            'sentences': sentences, 'sentence_ids': sentence_ids, 'instruction_id': instruction_id,
            'index': index, 'total': total}


def parse(data):
    """The JSON object in ``data`` (ValueError if it is not JSON or not an object)."""
    found = json.loads(data)
    if not isinstance(found, dict):
        raise ValueError(f'not a JSON object but a {type(found).__name__}')
    return found


def missing(payload, keys):
    """The keys of ``keys`` that ``payload`` lacks (empty if it is whole)."""
    return [k for k in keys if k not in payload]
