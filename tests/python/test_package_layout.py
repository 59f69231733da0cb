"""The Python package's layout shows its parts, and their dependencies point one way.

bindings/vo2sim/README.md lists the rooms in dependency order, each a set of top-level modules
and folders; a module may import from its own room and the rooms before it only, and never a
private name of another module. Every import counts, those inside functions too.
"""
import ast
import re

from conftest import ROOT

PACKAGE = ROOT / "bindings" / "vo2sim"
ROOM_RE = re.compile(r"^\d+\. (\w+): (.+)$", re.M)


def rooms():
    """[(room, members)] in the README's order; a member is a module name or a folder 'name/'."""
    text = (PACKAGE / "README.md").read_text().split("<!-- rooms -->", 1)[1]
    listed = [(room, re.findall(r"`([\w]+/?)`", members)) for room, members in ROOM_RE.findall(text)]
    assert listed, "bindings/vo2sim/README.md lists no rooms"
    return listed


def module_name(path):
    """'vo2sim.predict.pipeline' for bindings/vo2sim/predict/pipeline.py ('vo2sim' for __init__)."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def room_of(module):
    """The room of a vo2sim module name (its top-level module or folder)."""
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else "__init__"
    for room, members in rooms():
        if top in members or (len(parts) > 1 and top + "/" in members and (PACKAGE / top).is_dir()):
            return room
    raise AssertionError(f"{module} is in no room of bindings/vo2sim/README.md")


def sources():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _is_module(name):
    rel = name.split(".")[1:]
    path = PACKAGE.joinpath(*rel) if rel else PACKAGE
    return (path.with_suffix(".py").exists() or (path / "__init__.py").exists()
            or (rel == ["_core"]))  # the compiled module, built from bindings/src


def imports(module, source, is_package):
    """(line, target module, imported name or None) for every vo2sim import in a module's source."""
    package = module if is_package else module.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, None) for a in node.names if a.name.split(".")[0] == "vo2sim"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "vo2sim":
                continue
            for a in node.names:
                if _is_module(f"{target}.{a.name}"):
                    out.append((node.lineno, f"{target}.{a.name}", None))
                else:
                    out.append((node.lineno, target, a.name))
    return out


def violations(module, source, is_package=False):
    """The upward and private imports of one module, as messages."""
    order = {room: i for i, (room, _) in enumerate(rooms())}
    here = room_of(module)
    bad = []
    for line, target, name in imports(module, source, is_package):
        there = room_of(target)
        upward = f"{module}:{line} ({here}) imports {target} ({there})"
        if order[there] > order[here] and upward not in bad:
            bad.append(upward)
        if name is not None and name.startswith("_") and not name.startswith("__") and target != module:
            bad.append(f"{module}:{line} imports the private {target}.{name}")
    return bad


def test_every_module_lives_in_a_listed_room_and_every_folder_has_a_readme():
    listed = [m for _, members in rooms() for m in members]
    assert len(listed) == len(set(listed)), "a member is listed twice"
    for p in sources():
        room_of(module_name(p))
    for m in listed:
        if m.endswith("/"):
            assert len((PACKAGE / m / "README.md").read_text().split()) > 20, m
        else:
            assert _is_module(f"vo2sim.{m}") or m == "__init__", f"the README lists {m}, which does not exist"
    folders = {p.name + "/" for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert folders <= set(listed), f"folders in no room: {sorted(folders - set(listed))}"


def test_no_module_imports_upward_or_another_modules_private_names():
    files = sources()
    assert len(files) > 50
    bad = []
    for p in files:
        bad += violations(module_name(p), p.read_text(), p.name == "__init__.py")
    assert not bad, "\n".join(bad)


def test_the_check_catches_an_upward_and_a_private_import():
    """The rules are not vacuous: the pipeline importing a report inside a function, and a
    ground module importing a private name of another, are reported; the same imports from the
    command line are not upward."""
    planted = ("def f():\n    from ..reports.report import write_report\n"
               "from .evaluate import task_for_spec\n")
    assert violations("vo2sim.predict.pipeline", planted) == [
        "vo2sim.predict.pipeline:2 (pipeline) imports vo2sim.reports.report (reports)"]
    assert violations("vo2sim.cli.predict", planted.replace("from .evaluate", "from ..evaluate")) == []
    assert violations("vo2sim.files", "from .jsonfile import _schema\n") == [
        "vo2sim.files:1 imports the private vo2sim.jsonfile._schema"]
    assert violations("vo2sim.files", "import vo2sim.leg\n") == ["vo2sim.files:1 (ground) imports vo2sim.leg (core)"]
