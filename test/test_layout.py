"""The house (SPEC §3): dependencies run one way, nothing circles.

usv_interfaces_py (the shared contract) <- usv_sim (the vessel and the world) <- usv_planner
(the planner) <- usv_tools (the tools that compose them). Every import of every module is
read, function-level ones included: an import of a higher floor fails, and so does an import
cycle between modules of one package.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FLOORS = {'usv_interfaces_py': 0, 'usv_sim': 1, 'usv_planner': 2, 'usv_tools': 3}


def _modules():
    for pkg in FLOORS:
        for path in sorted((ROOT / pkg).rglob('*.py')):
            yield pkg, path


def _imports(pkg: str, path: Path):
    """(line, module) for every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg if node.level == 1 else ''
                mod = f'{base}.{node.module}' if node.module else base
                if node.module is None:
                    for a in node.names:
                        yield node.lineno, f'{base}.{a.name}'
                    continue
                yield node.lineno, mod
            else:
                yield node.lineno, node.module


def test_every_package_is_scanned():
    names = {p for p, _ in _modules()}
    assert names == set(FLOORS)


@pytest.mark.parametrize('pkg,path', list(_modules()), ids=lambda v: str(v)
                         if isinstance(v, str) else v.relative_to(ROOT).as_posix())
def test_no_upward_import(pkg, path):
    bad = []
    for line, mod in _imports(pkg, path):
        top = mod.split('.')[0]
        if top.startswith('usv_') and (top not in FLOORS or FLOORS[top] > FLOORS[pkg]):
            bad.append(f'{path.relative_to(ROOT)}:{line}: {pkg} imports {mod}')
    assert not bad, '\n'.join(bad)


def test_no_import_cycles():
    graph: dict[str, set[str]] = {}
    for pkg, path in _modules():
        name = '.'.join(path.relative_to(ROOT).with_suffix('').parts)
        name = name.removesuffix('.__init__')
        graph.setdefault(name, set())
        for _, mod in _imports(pkg, path):
            if mod.split('.')[0] in FLOORS:
                graph[name].add(mod)
    known = set(graph)
    edges = {m: {d if d in known else d.rsplit('.', 1)[0] for d in deps} & known - {m}
             for m, deps in graph.items()}
    # a package's __init__ importing nothing of its own modules: drop package -> module edges
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m: str, stack: list[str]) -> bool:
        state[m] = 1
        for d in sorted(edges[m]):
            if state.get(d) == 1:
                cycle.extend(stack[stack.index(d):] + [m, d] if d in stack else [m, d])
                return True
            if state.get(d) is None and visit(d, stack + [d]):
                return True
        state[m] = 2
        return False

    for m in sorted(edges):
        if state.get(m) is None and visit(m, [m]):
            break
    assert not cycle, 'import cycle: ' + ' -> '.join(cycle)


def test_the_check_can_fail(tmp_path):
    """The scanner sees a function-level upward import (the kind the house had)."""
    src = tmp_path / 'mod.py'
    src.write_text('def f():\n    from usv_planner.cost import zone_at\n')
    assert [m for _, m in _imports('usv_sim', src)] == ['usv_planner.cost']
