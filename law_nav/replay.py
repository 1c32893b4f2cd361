"""``law-nav replay``: run every gold action sequence on its map and report what fails."""

from law_nav import corpus


def replay_all(policy='right'):
    """Return {"single": {...}, "paragraph": {...}} with pass/fail counts and failing ids."""
    report = {}
    for name, examples in (('single', corpus.load_single(policy)),
                           ('paragraph', corpus.load_paragraphs(policy))):
        failures = {e.id: why for e in examples if (why := corpus.replay(e))}
        report[name] = {'pass': len(examples) - len(failures), 'fail': len(failures),
                        'failures': list(failures), 'reasons': failures}
    return report
