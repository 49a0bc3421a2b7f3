"""The import graph (docs/ARCHITECTURE.md): host layers pointing one way, one door to the firmware.

Read from the source with ``ast`` (nothing is imported), so a violation names the file and line:

* a host module imports only modules of a lower layer, or modules of its own room (``link``,
  ``method``, the product modules at the top, …);
* no import circle, inside a room or across rooms;
* the project's own modules are imported at the top of a module, where the graph can be read (the
  CLI's table loads command modules by name, which is the one exception: it is not an import
  statement);
* a command imports no other command (shared options live in ``commands/_common``);
* the firmware tree is a layer of its own: the host (its modules, the tests, the tools) reaches it
  only through the gateway ``omnihoming.fw`` — never by the package name the gateway registers,
  never by a firmware module's own name put on ``sys.path`` — and the firmware imports nothing of
  the host (a board has no host package);
* every host module is named in ARCHITECTURE.md's table, in its room's row, and every firmware
  module in the firmware table, in its folder's row;
* a host module uses no other module's private (``_name``) names: what another module needs has a
  public name (a module such as ``commands/_common`` is private to its room, not a name);
* no MicroPython program lives in a Python string (host, tests, tools): a program given to an
  interpreter with ``-c``, or a string that imports the firmware's or the board's modules, is a
  program no editor or linter sees; it belongs in a ``.py`` file (``tests/mpy_lib/`` for the tests'
  probes, ``host/omnihoming/bench/probes/`` for the bench's), parameterised by its arguments.

Each check is a function of a module's source text, and the tests at the end feed the checks
planted modules that break them, so a check that could no longer fail would be noticed.
"""

import ast
import functools
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "host" / "omnihoming"
FIRMWARE = REPO / "firmware"
ARCHITECTURE = REPO / "docs" / "ARCHITECTURE.md"

#: room -> layer. A module may import from a lower layer or from its own room.
LAYERS = {
    "base": 0,  # errors, units (the feature record's), the package itself
    "firmware": 1,  # fw: the one door to the firmware tree (edges, wire, the virtual world, …)
    "link": 1,  # the wire: schema, codec, stream decoder, session, ports
    "method": 1,  # the homing method: pure computation on feature arrays (no board)
    "product": 2,  # scanfile, places, acquire, homing, plots, report
    "rig": 3,  # the virtual board, the image, flashing, the fault line, opening a board
    "evaluation": 3,  # scenes with truth, errors, calibration, the fuzzy oracle
    "peers": 3,  # other ways to compute the fuzzy pair, for the bench
    "bench": 4,  # homing bench sections
    "commands": 5,  # the CLI and its command modules
}
BASE = {"omnihoming", "omnihoming.errors", "omnihoming.units", "omnihoming.progress"}
GATEWAY = "omnihoming.fw"
CLI = {"omnihoming.cli", "omnihoming.__main__"}

#: The name the gateway registers the firmware tree under (host/omnihoming/fw.py, setup.py).
FIRMWARE_PACKAGE = "omnihoming_fw"
#: The host package's top-level names: the firmware may import none of them.
HOST_NAMES = {"omnihoming", FIRMWARE_PACKAGE}
#: The firmware's top-level module and package names (what a board imports flat): the host
#: importing one of them has put the tree on sys.path, a side door.
FIRMWARE_TOP = {p.stem for p in FIRMWARE.glob("*.py")} | {
    p.name for p in FIRMWARE.iterdir() if (p / "__init__.py").is_file()}


#: MicroPython programs the bench runs on the unix port: data of the bench, not host modules.
BENCH_PROBES = PACKAGE / "bench" / "probes"


def _modules():
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if BENCH_PROBES in path.parents:
            continue
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()
#: Python that runs under CPython beside the host package and may use the firmware: the tests and
#: the tools (the MicroPython-side fakes in tests/mpy_lib run with the firmware, on the board's side).
HOST_SIDE_FILES = sorted(REPO.glob("tests/*.py")) + sorted(REPO.glob("tools/*.py"))
#: What runs on a board (or beside the firmware under the unix port): it may not name the host.
BOARD_SIDE_FILES = (sorted(FIRMWARE.rglob("*.py")) + sorted(REPO.glob("tests/mpy_lib/*.py"))
                    + sorted(BENCH_PROBES.glob("*.py")))
#: Python that may start MicroPython or run the firmware: everything but the board side.
PROGRAM_CHECKED_FILES = sorted(set(MODULES.values())) + HOST_SIDE_FILES


def _package(name):
    return MODULES[name].name == "__init__.py" if name in MODULES else False


def room(name):
    if name in BASE:
        return "base"
    if name == GATEWAY:
        return "firmware"
    if name in CLI:
        return "commands"
    parts = name.split(".")
    if len(parts) > 2 or (len(parts) == 2 and _package(name)):
        return parts[1]
    return "product"


def _target(node_module, name):
    full = "%s.%s" % (node_module, name)
    return full if full in MODULES else node_module


def _tree(source, filename):
    return ast.parse(source, filename)


def import_statements(tree):
    """(imported module, names, line, at top level) for every absolute import in a module."""
    top = set(id(n) for n in tree.body)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.module, [a.name for a in node.names], node.lineno, id(node) in top))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                out.append((alias.name, [], node.lineno, id(node) in top))
    return out


def project_imports(tree):
    """(target module, line, at top level) for each import of a host module in the tree."""
    out = []
    for module, names, line, top in import_statements(tree):
        if module.split(".")[0] != "omnihoming":
            continue
        if names:
            out.extend((_target(module, n), line, top) for n in names)
        else:
            out.append((module, line, top))
    return out


@functools.lru_cache(maxsize=None)
def imports(name):
    return tuple(project_imports(_tree(MODULES[name].read_text(), str(MODULES[name]))))


def _strings(tree):
    """(text, line) of every string constant that is not a docstring."""
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docs.add(id(body[0].value))
    return [(n.value, n.lineno) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]


def side_doors(source, filename, by_name=True):
    """Ways into the firmware tree other than the gateway, in host-side code: an import of the
    registered package, an import of a firmware module by its flat name (the tree on sys.path), and
    (``by_name``: the host package's own modules) the package's name in a string (importlib)."""
    tree = _tree(source, filename)
    bad = []
    for module, _names, line, _top in import_statements(tree):
        top = module.split(".")[0]
        if top == FIRMWARE_PACKAGE:
            bad.append("%s:%d imports %s (take it from %s)" % (filename, line, module, GATEWAY))
        elif top in FIRMWARE_TOP:
            bad.append("%s:%d imports the firmware's %s by its flat name (take it from %s)"
                       % (filename, line, module, GATEWAY))
    if by_name:
        for text, line in _strings(tree):
            if text.split(".")[0] == FIRMWARE_PACKAGE:
                bad.append("%s:%d names the firmware package %r (take it from %s)"
                           % (filename, line, text, GATEWAY))
    return bad


def host_names_in_firmware(source, filename):
    """The host's names in board-side code: an import of the host package or of the name the host
    registers the tree under, or either name in a string."""
    tree = _tree(source, filename)
    bad = []
    for module, _names, line, _top in import_statements(tree):
        if module.split(".")[0] in HOST_NAMES:
            bad.append("%s:%d imports %s: the firmware imports nothing of the host" % (filename, line, module))
    for text, line in _strings(tree):
        if re.search(r"\bomnihoming", text):
            bad.append("%s:%d names the host (%r)" % (filename, line, text[:60]))
    return bad


def private_uses(source, filename):
    """Another host module's ``_name`` imported or read as an attribute of an imported module."""
    tree = _tree(source, filename)
    bound, bad = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "omnihoming":
            for alias in node.names:
                target = "%s.%s" % (node.module, alias.name)
                if target in MODULES:  # a module: its attributes are checked below
                    bound[alias.asname or alias.name] = target
                elif alias.name.startswith("_") and not alias.name.startswith("__"):
                    bad.append("%s:%d imports %s.%s" % (filename, node.lineno, node.module, alias.name))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "omnihoming" and alias.asname:
                    bound[alias.asname] = alias.name
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id in bound and node.attr.startswith("_") \
                and not node.attr.startswith("__") and "%s.%s" % (bound[node.value.id], node.attr) not in MODULES:
            bad.append("%s:%d reads %s.%s" % (filename, node.lineno, bound[node.value.id], node.attr))
    return bad


# --- MicroPython programs as files, not strings ------------------------------------------------

#: Modules only a board (or the unix port beside the firmware, with the tests' fakes) imports: a
#: string importing one of them is a program for it.
BOARD_ONLY = FIRMWARE_TOP | {"micropython", "machine", "rp2", "fakehw", "chipcost", "relative_loop"}


def _calls_micropython(node):
    """An expression naming the unix port: a call or name with ``micropython`` in it."""
    for n in ast.walk(node):
        name = n.id if isinstance(n, ast.Name) else n.attr if isinstance(n, ast.Attribute) else None
        if name and "micropython" in name.lower():
            return True
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value.endswith("micropython"):
            return True
    return False


def _command_parts(node):
    """The elements of a command built from list displays and ``+`` (in order)."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        return _command_parts(node.left) + _command_parts(node.right)
    if isinstance(node, (ast.List, ast.Tuple)):
        return list(node.elts)
    return [node]


def _imports_board_modules(text, one_line=False):
    """The string is a program that imports the firmware's or the board's modules (templating
    such as ``%(n)d`` or ``%s`` read as a number first, so that a template parses). A string of
    several lines counts when a line of it imports one, parsed or not; a one-line string only with
    ``one_line`` (a piece of a program being built) and when it parses (``"import wire"`` is code,
    ``"import edges failed"`` a sentence)."""
    if "\n" not in text.strip() and not one_line:
        return []
    code = re.sub(r"%(\([^)]*\))?[-#0 +]*\d*(\.\d+)?[diouxXeEfFgGcrsa]", "0", text)
    try:
        tree = ast.parse(code)
    except SyntaxError:
        if "\n" not in text.strip():
            return []
        found = re.findall(r"^\s*(?:from|import)\s+([\w.]+)", text, re.M)
        return sorted({f.split(".")[0] for f in found} & BOARD_ONLY)
    names = {m.split(".")[0] for m, _n, _l, _t in import_statements(tree)}
    return sorted(names & BOARD_ONLY)


#: The tests' helpers that run a probe of tests/mpy_lib (tests/conftest.py): their first argument
#: names the probe's module.
PROBE_RUNNERS = {"run_micropython", "micropython_command", "run_case"}


def _callee(call):
    f = call.func
    return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None


def embedded_programs(source, filename):
    """MicroPython programs in strings: a command that gives the unix port a program with ``-c``
    (not an empty one: ``-c ""`` starts its REPL), a probe runner of the tests given anything but
    a module's name (a string built by ``+`` or ``%``, a string of code), and any string
    (docstrings aside) that is a program importing the firmware's or the board's modules, whatever
    runs it."""
    tree = _tree(source, filename)
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.List, ast.BinOp)) and _calls_micropython(node):
            parts = _command_parts(node)
            for k, part in enumerate(parts[:-1]):
                nxt = parts[k + 1]
                if isinstance(part, ast.Constant) and part.value == "-c" and not (
                        isinstance(nxt, ast.Constant) and nxt.value == ""):
                    bad.append("%s:%d gives micropython a program with -c (put it in a .py file)"
                               % (filename, node.lineno))
        if isinstance(node, ast.Call) and _callee(node) in PROBE_RUNNERS and node.args:
            first = node.args[0]
            if not isinstance(first, (ast.Name, ast.Attribute)) and not (
                    isinstance(first, ast.Constant) and isinstance(first.value, str)
                    and re.fullmatch(r"\w+", first.value)):
                bad.append("%s:%d %s is given a program, not a probe's module name (put it in a "
                           ".py file of tests/mpy_lib)" % (filename, node.lineno, _callee(node)))
    # one-line strings that are pieces of a program being built: operands of + or %
    pieces = {id(side) for node in ast.walk(tree)
              if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Mod))
              for side in (node.left, node.right)}
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Constant) and isinstance(node.value, str)):
            continue
        if "\n" in node.value.strip() or id(node) not in pieces:
            continue
        names = _imports_board_modules(node.value, one_line=True)
        if names:
            bad.append("%s:%d a string is a piece of a MicroPython program (it imports %s): put "
                       "the program in a .py file" % (filename, node.lineno, ", ".join(names)))
    for text, line in _strings(tree):
        names = _imports_board_modules(text)
        if names:
            bad.append("%s:%d a string is a MicroPython program (it imports %s): put it in a "
                       ".py file" % (filename, line, ", ".join(names)))
    return sorted(set(bad))


#: This file: its planted programs (below) are the check's own test cases.
HERE = Path(__file__).resolve()


@pytest.mark.parametrize("path", [p for p in PROGRAM_CHECKED_FILES if p != HERE],
                         ids=lambda p: str(p.relative_to(REPO)))
def test_no_micropython_program_lives_in_a_string(path):
    rel = path.relative_to(REPO).as_posix()
    bad = embedded_programs(path.read_text(), rel)
    assert not bad, "\n".join(bad)


# --- ARCHITECTURE.md's table ------------------------------------------------------------------

def table_rows(text, first="room"):
    """First cell -> the names in backticks of the row's modules cell (parenthesised notes left
    out), from the table whose header starts ``| <first> | modules |``."""
    rows, inside = {}, False
    for line in text.splitlines():
        if re.match(r"\|\s*%s\s*\|\s*modules\s*\|" % first, line):
            inside = True
            continue
        if not inside:
            continue
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or set(cells[0]) <= set("-: "):
            continue
        modules = cells[1]
        while True:  # leave out the notes in parentheses (innermost first)
            stripped = re.sub(r"\([^()]*\)", "", modules)
            if stripped == modules:
                break
            modules = stripped
        rows[cells[0].replace("`", "")] = set(re.findall(r"`([\w.]+)`", modules))
    return rows


def _room_of_row(cell):
    return re.sub(r"[/]", "", cell).split()[0].lower()


def missing_from_table(modules, text):
    """The host modules (not packages) the table does not name in their room's row."""
    rows = {_room_of_row(k): v for k, v in table_rows(text).items()}
    missing = []
    for name in sorted(modules):
        if name in modules and modules[name].name == "__init__.py":
            continue
        leaf = name.split(".")[-1]
        here = room(name)
        if leaf not in rows.get(here, ()):
            missing.append("%s (room %s)" % (name, here))
    return missing


def firmware_missing_from_table(paths, text):
    """The firmware files (not packages) the firmware table does not name in their folder's row
    (``top`` for the tree's own top level, ``boards/<kind>/`` for a board's)."""
    rows = table_rows(text, first="part")
    missing = []
    for path in sorted(paths):
        rel = path.relative_to(FIRMWARE)
        if rel.name == "__init__.py":
            continue
        row = "top" if rel.parent == Path(".") else rel.parent.as_posix() + "/"
        if path.stem not in rows.get(row, ()):
            missing.append("%s (row %s)" % (rel.as_posix(), row))
    return missing


# --- the host's layers -------------------------------------------------------------------------

def test_the_rooms_cover_every_module():
    assert {room(m) for m in MODULES} <= set(LAYERS)
    assert "omnihoming.link.session" in MODULES and room("omnihoming.link.session") == "link"
    assert room("omnihoming.scanfile") == "product" and room("omnihoming.rig") == "rig"
    assert room(GATEWAY) == "firmware" and room("omnihoming.units") == "base"


def upward(name, targets):
    here = room(name)
    bad = []
    for target, line, _top in targets:
        there = room(target)
        if there != here and LAYERS[there] >= LAYERS[here]:
            bad.append("%s:%d imports %s (%s, layer %d) from %s (layer %d)"
                       % (name, line, target, there, LAYERS[there], here, LAYERS[here]))
    return bad


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_point_down_or_stay_in_their_room(name):
    bad = upward(name, imports(name))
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


# --- the firmware as a layer: one door in, nothing of the host out -------------------------------

@pytest.mark.parametrize("name", sorted(set(MODULES) - {GATEWAY}))
def test_the_host_reaches_the_firmware_only_through_the_gateway(name):
    bad = side_doors(MODULES[name].read_text(), str(MODULES[name].relative_to(REPO)))
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("path", HOST_SIDE_FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_tests_and_tools_reach_the_firmware_only_through_the_gateway(path):
    # (their strings may name the installed package: the wheel's test looks for it in the wheel)
    bad = side_doors(path.read_text(), str(path.relative_to(REPO)), by_name=False)
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("path", BOARD_SIDE_FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_the_firmware_imports_nothing_of_the_host(path):
    bad = host_names_in_firmware(path.read_text(), str(path.relative_to(REPO)))
    assert not bad, "\n".join(bad)


def test_the_gateway_is_the_one_module_naming_the_firmware_package():
    # the rule above exempts exactly one module, and that module does name the package
    text = MODULES[GATEWAY].read_text()
    assert side_doors(text, "fw.py"), "the gateway no longer imports the firmware package"
    assert FIRMWARE_TOP >= {"edges", "wire", "main", "boards"}


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_uses_another_modules_private_names(name):
    bad = private_uses(MODULES[name].read_text(), str(MODULES[name].relative_to(REPO)))
    assert not bad, "\n".join(bad)


def test_every_host_module_is_in_the_architecture_table():
    missing = missing_from_table(MODULES, ARCHITECTURE.read_text())
    assert not missing, "docs/ARCHITECTURE.md's table does not name: " + ", ".join(missing)


def test_every_firmware_module_is_in_the_architecture_table():
    missing = firmware_missing_from_table(FIRMWARE.rglob("*.py"), ARCHITECTURE.read_text())
    assert not missing, "docs/ARCHITECTURE.md's firmware table does not name: " + ", ".join(missing)


# --- the checks fail on planted faults ------------------------------------------------------------

@pytest.mark.parametrize("source", [
    "import omnihoming_fw.edges as edges\n",
    "from omnihoming_fw.boards.virtual.world import World\n",
    "from omnihoming_fw import wire\n",
    "import sys\nsys.path.insert(0, 'firmware')\nimport edges\n",
    "from boards.virtual import world\n",
    "def f():\n    import wire\n",
    "import importlib\nedges = importlib.import_module('omnihoming_fw.edges')\n",
])
def test_a_side_door_into_the_firmware_is_caught(source):
    assert side_doors(source, "planted.py")


@pytest.mark.parametrize("source", [
    "from omnihoming.fw import edges, world\n",
    "from omnihoming.fw import FIRMWARE_DIR\nfrom omnihoming.method.config import DEFAULT\n",
    "import omnihoming.fw\n",
    '"""A module about omnihoming_fw in its docstring."""\nimport json\n',
])
def test_the_gateway_is_no_side_door(source):
    assert side_doors(source, "planted.py") == []


@pytest.mark.parametrize("source", [
    "from omnihoming_fw import edges_ref\n",
    "try:\n    import wire_ref\nexcept ImportError:\n    from omnihoming_fw import wire_ref\n",
    "from omnihoming.units import RCD_TOL_MM\n",
    "import omnihoming\n",
    "name = 'omnihoming_fw.edges_ref'\n",
])
def test_the_host_named_in_the_firmware_is_caught(source):
    assert host_names_in_firmware(source, "planted.py")


def test_the_firmwares_own_imports_pass():
    source = ("import edges\nfrom boards.rp2040 import builder\nfrom . import world\n"
              "if '.' in __name__:\n    from . import edges_ref\nelse:\n    import edges_ref\n")
    assert host_names_in_firmware(source, "planted.py") == []


def test_a_method_module_importing_the_firmware_is_caught():
    # method (layer 1) and the gateway (layer 1, its own room) are independent: the method has no
    # board, so the edge detector's constants come to it from ``units`` (layer 0)
    planted = project_imports(_tree("from omnihoming.fw import edges\nfrom omnihoming import units\n",
                                    "fuzzify.py"))
    bad = upward("omnihoming.method.fuzzify", planted)
    assert len(bad) == 1 and "omnihoming.fw" in bad[0]


def test_a_module_missing_from_the_table_is_caught():
    table = ("| room | modules | what it is |\n|---|---|---|\n"
             "| `link/` | `schema` (the code enums `cobs`), `codec` | the wire |\n"
             "| base | `errors`, `units` | |\n\nAfter the table: `stream`.\n")
    planted = {"omnihoming.link": PACKAGE / "link" / "__init__.py",
               "omnihoming.link.schema": PACKAGE / "link" / "schema.py",
               "omnihoming.link.cobs": PACKAGE / "link" / "cobs.py",
               "omnihoming.link.stream": PACKAGE / "link" / "stream.py",
               "omnihoming.errors": PACKAGE / "errors.py"}
    # cobs is named only inside a note and stream only after the table: both missing; the package
    # itself is not a row entry
    assert missing_from_table(planted, table) == ["omnihoming.link.cobs (room link)",
                                                  "omnihoming.link.stream (room link)"]


@pytest.mark.parametrize("source", [
    "from omnihoming.method.match import _admissible\n",
    "from omnihoming.method import fuzzy\nfuzzy._boxes(1, 2, 3, 4, 5)\n",
    "import omnihoming.method.fusion as fusion\nfusion._inv2(0)\n",
])
def test_a_private_name_used_across_modules_is_caught(source):
    assert private_uses(source, "planted.py")


def test_public_names_and_private_modules_pass():
    source = ("from omnihoming.commands import _common\nfrom omnihoming.method import fuzzy\n"
              "from omnihoming.method.match import admissible\n_common.add_port(None)\n"
              "fuzzy.input_boxes(1, 2, 3, 4, 5)\nfuzzy.__name__\n")
    assert private_uses(source, "planted.py") == []


def test_a_firmware_module_missing_from_its_table_is_caught():
    table = ("| part | modules | what it is |\n|---|---|---|\n"
             "| top | `main`, `wire` (and `edges` in a note) | |\n"
             "| `boards/virtual/` | `hw` | |\n")
    planted = [FIRMWARE / "main.py", FIRMWARE / "wire.py", FIRMWARE / "edges.py",
               FIRMWARE / "boards" / "virtual" / "hw.py", FIRMWARE / "boards" / "virtual" / "world.py",
               FIRMWARE / "boards" / "rp2040" / "__init__.py"]
    assert firmware_missing_from_table(planted, table) == [
        "boards/virtual/world.py (row boards/virtual/)", "edges.py (row top)"]


@pytest.mark.parametrize("source", [
    # the bench's old way: a templated program given to the port with -c
    'import subprocess\n_T = """\nimport json, main\nfor k in range(%(repeats)d):\n    pass\n"""\n'
    'subprocess.run([micropython_exe(), "-c", _T % {"repeats": 3}])\n',
    # a command assembled by concatenation, the program in a variable
    'cmd = [micropython_exe()] + ["-X", "heapsize=64k"] + ["-c", SERVE % setup]\n',
    # a program in a string run under CPython: it imports the board's fakes and the firmware
    'script = """\nimport sys\nfrom fakehw import FakeClock\nfrom boards.rp2040 import builder\n"""\n'
    'subprocess.run([sys.executable, "-c", script])\n',
    # a test prelude passed to a helper that writes it to a file
    'PRELUDE = """\nfrom machine import Pin\nimport fakehw\n"""\nrun(PRELUDE + body)\n',
    # a program the port reads from a path held in a variable (exe) with -c
    'exe = shutil.which("micropython")\nsubprocess.run([exe, "-c", "import wire\\nprint(1)"])\n',
    # the tests' runner given a program built from one-line pieces (none of them multi-line)
    'code = "from boards.rp2040 import ramp\\n" + "".join(lines)\nrun_micropython(code)\n',
    'run_micropython("from boards.rp2040 import ramp\\n" + "".join(lines))\n',
    # a one-line program, to any runner
    'out = run_micropython("import scanner; print(scanner.tof_us(1, 2))")\n',
    'run_case("print(1)\\nprint(2)", "case")\n',
    'run_case(PROBE % 3, "case")\n',
])
def test_a_micropython_program_in_a_string_is_caught(source):
    assert embedded_programs(source, "planted.py")


@pytest.mark.parametrize("source", [
    'subprocess.run([micropython_exe(), str(PROBES / "virtual_heap.py")], cwd=d)\n',
    'cmd += ["-i", "-c", ""] if repl_only else ["-i", "main.py"]\ncmd = [micropython_exe()] + cmd\n',
    'subprocess.run([micropython_exe(), "-m", "_boot_probe"])\n',
    'subprocess.run([sys.executable, "-c", "import sys; print(sys.path)"])\n',
    '"""A docstring that shows a session:\n\n    import main\n    main.run()\n"""\n',
    'text = "the board imports wire.py and\\nthen edges.py"\n',
    'pytest.fail("import edges failed")\n',
    # a one-line command for a board's REPL (mpremote exec), not a program kept in the host
    'mpremote(port, ["exec", "import selftest; selftest.run()"])\n',
    'run_micropython("serve_virtual", stdin=b"", args=[json.dumps(faults)])\n',
    'run_case(PROBE, "acquire_locked")\nrun_case("cases_wire", "vectors", heap="256k")\n',
    'cmd, env = micropython_command(SERVE, heap, [json.dumps(faults or {})])\n',
])
def test_probes_run_from_files_pass(source):
    assert embedded_programs(source, "planted.py") == []
