"""No file vo2sim reads can run code or import objects: the package holds no deserializer that
can (pickle, marshal, shelve, yaml.load, numpy.load with pickles, ...) and no eval or exec. Read
from the package's syntax trees, so that a comment or a docstring that names them does not count
and an alias (``import pickle as p``) does."""
import ast
import pathlib

import vo2sim
from conftest import ROOT

PACKAGE = pathlib.Path(vo2sim.__file__).resolve().parent
SOURCES = sorted((ROOT / "bindings" / "vo2sim").rglob("*.py"))

#: Modules whose loaders build arbitrary objects from bytes.
CODE_LOADING_MODULES = {"pickle", "cPickle", "_pickle", "marshal", "shelve", "dill", "cloudpickle", "jsonpickle",
                        "joblib", "yaml", "ruamel", "torch", "pandas", "importlib", "runpy", "code", "codeop"}
#: Calls that run or load code, wherever they come from.
CODE_RUNNING_CALLS = {"eval", "exec", "compile", "__import__"}
#: Attribute calls that deserialize objects (numpy.load can unpickle; fromstring-like calls do not).
LOADING_ATTRIBUTES = {("np", "load"), ("numpy", "load"), ("yaml", "load"), ("yaml", "unsafe_load"),
                      ("pickle", "load"), ("pickle", "loads"), ("marshal", "loads"), ("np", "fromfile")}


def _problems(path: pathlib.Path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in CODE_LOADING_MODULES:
                    yield node.lineno, f"import {a.name}"
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] in CODE_LOADING_MODULES:
            yield node.lineno, f"from {node.module} import ..."
        elif isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id in CODE_RUNNING_CALLS:
                yield node.lineno, f"{f.id}(...)"
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and (f.value.id, f.attr) in LOADING_ATTRIBUTES:
                yield node.lineno, f"{f.value.id}.{f.attr}(...)"
            for kw in node.keywords:
                if kw.arg == "allow_pickle":
                    yield node.lineno, "allow_pickle="


def test_the_sources_are_the_installed_package():
    assert {p.relative_to(ROOT / "bindings" / "vo2sim") for p in SOURCES} <= \
        {p.relative_to(PACKAGE) for p in PACKAGE.rglob("*.py")}
    assert len(SOURCES) > 20


def test_no_module_of_the_package_can_run_code_from_data():
    found = [f"{p.relative_to(ROOT)}:{line}: {what}" for p in SOURCES for line, what in _problems(p)]
    assert not found, "code-running loaders in the package:\n" + "\n".join(found)


def test_the_checker_finds_what_it_looks_for(tmp_path):
    """The check itself: each loader, aliased or not, is found (and a docstring is not)."""
    bad = tmp_path / "bad.py"
    bad.write_text('"""pickle, eval and yaml.load are named here only"""\n'
                   "import pickle as p\nfrom marshal import loads\nimport numpy as np\n"
                   "x = eval('1')\ny = np.load('f.npy', allow_pickle=True)\nexec('pass')\n")
    found = [what for _, what in _problems(bad)]
    assert found.count("import pickle") == 1 and "from marshal import ..." in found
    assert {"eval(...)", "exec(...)", "np.load(...)", "allow_pickle="} <= set(found)
    assert len(found) == 6
