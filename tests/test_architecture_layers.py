"""The host package's import graph (docs/ARCHITECTURE.md): layers pointing one way, no circles.

Read from the source with ``ast`` (nothing is imported), so a violation names the file and line:

* a module imports only modules of a lower layer, or modules of its own room (``link``, ``method``,
  the product modules at the top, …);
* no import circle, inside a room or across rooms;
* the project's own modules are imported at the top of a module, where the graph can be read (the
  CLI's table loads command modules by name, which is the one exception: it is not an import
  statement);
* a command imports no other command (shared options live in ``commands/_common``).
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "host" / "omnihoming"

#: room -> layer. A module may import from a lower layer or from its own room.
LAYERS = {
    "base": 0,  # errors, fw (the firmware tree as importable modules), the package itself
    "link": 1,  # the wire: schema, codec, stream decoder, session, ports
    "method": 1,  # the homing method: pure computation on feature arrays
    "product": 2,  # scanfile, places, acquire, homing, plots, report
    "rig": 3,  # the virtual board, the image, flashing, the fault line, opening a board
    "evaluation": 3,  # scenes with truth, errors, calibration, the fuzzy oracle
    "peers": 3,  # other ways to compute the fuzzy pair, for the bench
    "bench": 4,  # homing bench sections
    "commands": 5,  # the CLI and its command modules
}
BASE = {"omnihoming", "omnihoming.errors", "omnihoming.fw"}
CLI = {"omnihoming.cli", "omnihoming.__main__"}


def _modules():
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def room(name):
    if name in BASE:
        return "base"
    if name in CLI:
        return "commands"
    parts = name.split(".")
    if len(parts) > 2 or (len(parts) == 2 and MODULES[name].name == "__init__.py"):
        return parts[1]
    return "product"


def _target(node_module, name):
    full = "%s.%s" % (node_module, name)
    return full if full in MODULES else node_module


def imports(name):
    """(target module, line, at top level) for each import of a project module in ``name``."""
    tree = ast.parse(MODULES[name].read_text(), str(MODULES[name]))
    top = set(id(n) for n in tree.body)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "omnihoming":
            for alias in node.names:
                out.append((_target(node.module, alias.name), node.lineno, id(node) in top))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "omnihoming":
                    out.append((alias.name, node.lineno, id(node) in top))
    return out


def test_the_rooms_cover_every_module():
    assert {room(m) for m in MODULES} <= set(LAYERS)
    assert "omnihoming.link.session" in MODULES and room("omnihoming.link.session") == "link"
    assert room("omnihoming.scanfile") == "product" and room("omnihoming.rig") == "rig"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_point_down_or_stay_in_their_room(name):
    here = room(name)
    bad = []
    for target, line, _top in imports(name):
        there = room(target)
        if there != here and LAYERS[there] >= LAYERS[here]:
            bad.append("%s:%d imports %s (%s, layer %d) from %s (layer %d)"
                       % (MODULES[name].name, line, target, there, LAYERS[there], here, LAYERS[here]))
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_own_modules_are_imported_at_the_top(name):
    nested = ["%s:%d %s" % (MODULES[name], line, t) for t, line, top in imports(name) if not top]
    assert not nested, "\n".join(nested)


def test_no_command_imports_another_command():
    bad = []
    for name in MODULES:
        if name.startswith("omnihoming.commands."):
            for target, line, _top in imports(name):
                if target.startswith("omnihoming.commands.") and target != "omnihoming.commands._common":
                    bad.append("%s:%d imports %s" % (name, line, target))
    assert not bad, "\n".join(bad)


def _cycles(graph):
    """Every strongly connected component with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def graph():
    # importing a package's submodule runs the package first: a module depends on its parents too
    g = {}
    for name in MODULES:
        deps = set()
        for target, _line, _top in imports(name):
            deps.add(target)
        g[name] = sorted(d for d in deps if d != name)
    return g


def test_there_is_no_import_circle():
    assert _cycles(graph()) == []


def test_the_cycle_finder_finds_a_circle():
    # the check above can fail: a planted circle a -> b -> c -> a (and a lone d) is reported
    assert _cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]
    assert _cycles({"a": ["b"], "b": []}) == []
