"""The import structure, computed from the source with ``ast``: how deep intra-project imports go,
that no module imports a command-line verb, and that no test imports another test module."""
import ast
import functools

from conftest import REPO

PACKAGES = ('law_nav', 'law_nav_sim')
# The longest chain of intra-project imports, in modules, law_nav_sim's counted one by one (issue
# #10: it was 13 when verbs imported verbs). At 7 a verb sits on a library module that sits on
# evaluate, train or the planner's worker, e.g. cli.report -> report.measure -> train -> greedy ->
# pose_table -> law_nav_sim.observation -> law_nav_sim.world: a new import on such a path must go
# down, not up. 8 since the one decoder (law_nav.decoding, 2026-12-20) sits between evaluate or the
# planner's worker and the speaker: cli.report -> report.measure -> evaluate -> decoding -> speaker
# -> model -> features -> law_nav_sim.world.
MAX_DEPTH = 8


def modules(root=REPO):
    """{dotted module name: path} of every module of the two packages."""
    found = {}
    for package in PACKAGES:
        for path in (root / package).rglob('*.py'):
            parts = list(path.relative_to(root).with_suffix('').parts)
            found['.'.join(parts[:-1] if parts[-1] == '__init__' else parts)] = path
    return found


def imports(name, path, known):
    """The project modules that module ``name`` (at ``path``) imports, wherever in the file."""
    package = name if path.name == '__init__.py' else name.rpartition('.')[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:
                parts = package.split('.')[:len(package.split('.')) - node.level + 1]
                base = '.'.join(parts + ([base] if base else []))
            names = [base] + [f'{base}.{a.name}' for a in node.names]
        else:
            continue
        for target in names:
            while target and target not in known:
                target = target.rpartition('.')[0]
            if target and target != name:
                out.add(target)
    return out


def graph():
    found = modules()
    return {name: imports(name, path, found) for name, path in found.items()}


def longest_chain(edges):
    """The longest import chain (a list of modules) of the graph ``edges``."""
    @functools.lru_cache(None)
    def longest(name, seen=()):
        best = [name]
        for target in edges[name]:
            if target not in seen:
                chain = [name] + longest(target, seen + (name,))
                best = chain if len(chain) > len(best) else best
        return best
    return max((longest(name) for name in edges), key=len)


def test_longest_chain_counts_modules():
    edges = {'a': {'b'}, 'b': {'c'}, 'c': set(), 'd': {'c'}}
    assert longest_chain(edges) == ['a', 'b', 'c']
    assert longest_chain({'a': {'b'}, 'b': {'a'}}) in (['a', 'b'], ['b', 'a'])   # a cycle ends


def test_import_chains_stay_short():
    chain = longest_chain(graph())
    assert len(chain) <= MAX_DEPTH, ' -> '.join(chain)


def test_no_module_imports_a_verb():
    """A verb is a module of ``law_nav.cli`` (the package itself dispatches to them by name)."""
    for name, targets in graph().items():
        assert not [t for t in targets if t.startswith('law_nav.cli.')], name


def test_every_verb_is_a_module_of_cli():
    from law_nav.cli import COMMANDS
    assert {module for module, _ in COMMANDS.values()} == \
        {name for name in graph() if name.startswith('law_nav.cli.') and name != 'law_nav.cli.__main__'}


def test_the_sim_never_imports_law_nav():
    for name, targets in graph().items():
        if name.startswith('law_nav_sim'):
            assert not any(t == 'law_nav' or t.startswith('law_nav.') for t in targets), name


def test_no_test_imports_another_test_module():
    tests = {p.stem for p in (REPO / 'test').glob('test_*.py')}
    for path in (REPO / 'test').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ''] if isinstance(node, ast.ImportFrom) else []
            assert not any(n.split('.')[0] in tests for n in names), f'{path.name} imports {names}'


def test_every_test_helper_lives_in_helpers():
    loose = [p.name for p in (REPO / 'test').glob('*.py')
             if not p.name.startswith('test_') and p.name != 'conftest.py']
    assert loose == []
