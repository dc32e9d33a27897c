"""The layering of src/, read from the code's own imports (every import, also those inside
functions): no import cycle between modules, packages import one way only (description <-
actuation <- sim_node <- analysis), and inside each package the subpackages by job import
one way only: laws <- models <- cycle <- node in the simulator, a model never imports another
model, design tools never import nodes. docs/architecture.md draws it."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / 'src'
PACKAGES = ('jumper_description', 'jumper_actuation', 'jumper_sim_node', 'jumper_analysis')
#: the rank of each subpackage (or top-level module) inside its package: a module imports
#: only modules of its own package with a rank <= its own (and any lower package)
RANKS = {
    'jumper_description': {'design': 0, 'console': 0, 'ros': 1, 'cli': 1, '': 2},
    'jumper_actuation': {'laws': 0, 'protocol': 1, 'sequencing': 2, 'commander': 3,
                         'nodes': 4, '': 4},
    'jumper_sim_node': {'laws': 0, 'integrators': 0, 'models': 1, 'cycle': 2, 'node': 3,
                        '': 3},
    'jumper_analysis': {'metrics': 0, 'plots': 1, 'design': 2, 'bags': 3, 'nodes': 4,
                        '': 4},
}
#: modules that are nodes (ROS shells): nothing below them may import them
NODE_PARTS = {('jumper_actuation', 'nodes'), ('jumper_sim_node', 'node'),
              ('jumper_analysis', 'nodes')}


def modules() -> dict:
    """dotted module name -> path, for every module of the four packages (tests excluded)."""
    out = {}
    for pkg in PACKAGES:
        root = SRC / pkg / pkg
        for f in root.rglob('*.py'):
            parts = list(f.relative_to(SRC / pkg).with_suffix('').parts)
            if parts[-1] == '__init__':
                parts = parts[:-1]
            out['.'.join(parts)] = f
    return out


def imports(name: str, path: Path, known: dict) -> set:
    """The workspace modules ``name`` imports (resolved to modules, not packages' names)."""
    tree = ast.parse(path.read_text())
    pkg = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split('.')[:len(pkg.split('.')) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ''
            for a in node.names:
                full = f'{target}.{a.name}'
                out.add(full if full in known else target)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m in known and m != name}


@pytest.fixture(scope='module')
def graph():
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def _part(name: str) -> tuple:
    """(package, subpackage or top-level module name, '' for the package itself)."""
    parts = name.split('.')
    sub = parts[1] if len(parts) > 1 else ''
    ranks = RANKS[parts[0]]
    return parts[0], sub if sub in ranks else ''


def test_every_module_has_a_place(graph):
    for name in graph:
        pkg, sub = _part(name)
        assert sub or name == pkg or (name.count('.') == 1 and name.split('.')[1] in (
            'cli', '__main__')), f'{name}: not in a subpackage of {sorted(RANKS[pkg])}'


def test_no_import_cycles(graph):
    """Tarjan's strongly connected components of the module graph: all of size one."""
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert cycles == []


def test_imports_run_one_way(graph):
    bad = []
    for name, deps in graph.items():
        pkg, sub = _part(name)
        for dep in deps:
            dpkg, dsub = _part(dep)
            if PACKAGES.index(dpkg) > PACKAGES.index(pkg):
                bad.append(f'{name} -> {dep}: a higher package')
            elif dpkg == pkg and RANKS[pkg][dsub] > RANKS[pkg][sub]:
                bad.append(f'{name} -> {dep}: {dsub or dep} is above {sub or name}')
            elif (dpkg, dsub) in NODE_PARTS and (pkg, sub) not in NODE_PARTS and sub:
                bad.append(f'{name} -> {dep}: imports a node')
            elif pkg == dpkg == 'jumper_sim_node' and sub == dsub == 'models':
                a, b = name.split('.')[2:3], dep.split('.')[2:3]
                if a != b and {a[0], b[0]} <= {'prb', 'beam'}:
                    bad.append(f'{name} -> {dep}: a model imports another model')
    assert bad == [], '\n'.join(sorted(bad))
