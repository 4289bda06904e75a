"""The package's import graph has no cycle: neither between modules nor between packages
(tipcli.core, tipcli.scenario, tipcli.output, ...), counting imports inside functions too. Each
layer is a package (tipcli.common at the bottom: units, tables, errors, outlines, processes);
only the faces sit at the top of tipcli/."""
import ast

import pytest
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "tipcli"


def _modules() -> dict:
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = ("tipcli",) + path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _targets(module: str, path: Path, node, modules: dict) -> set:
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in modules}
    if node.level:
        base = module.split(".")
        if path.name != "__init__.py":
            base = base[:-1]
        base = base[:len(base) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    subs = {f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in modules}
    if len(subs) == len(node.names):  # "from . import a, b": the submodules, not the package
        return subs
    return subs | ({target} if target in modules else set())


def graph() -> dict:
    modules = _modules()
    edges = {}
    for name, path in modules.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                found |= _targets(name, path, node, modules)
        edges[name] = found - {name}
    return edges


def cycles(edges: dict) -> list:
    """The strongly connected components with more than one member (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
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

    for v in list(edges):
        if v not in index:
            visit(v)
    return out


def package(module: str) -> str:
    return ".".join(module.split(".")[:2])


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_another_that_imports_it_back():
    edges = graph()
    assert len(edges) > 40 and "tipcli.core.spectral" in edges
    assert cycles(edges) == []


def test_no_package_imports_another_that_imports_it_back():
    edges = graph()
    packages = {}
    for a, targets in edges.items():
        packages.setdefault(package(a), set()).update(package(b) for b in targets if package(b) != package(a))
    assert cycles(packages) == []


def test_the_shared_small_modules_import_nothing_of_the_package_above_them():
    edges = graph()
    for bottom in ("tipcli.common.units", "tipcli.common.tables", "tipcli.common.errors", "tipcli._version",
                   "tipcli.common.processes", "tipcli.common"):
        assert edges[bottom] == set(), (bottom, edges[bottom])
    assert edges["tipcli.common.outlines"] == {"tipcli.common.tables"}


def test_docs_model_md_names_every_module():
    text = (ROOT.parent / "docs" / "model.md").read_text(encoding="utf-8")
    missing = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if len(rel.parts) > 1 and rel.name == "__init__.py":  # a subpackage's marker
            continue
        name = rel.name if rel.parts[0] == "core" or len(rel.parts) == 1 else "/".join(rel.parts)
        short = rel.with_suffix("").name if len(rel.parts) > 1 and rel.parts[0] == "sweep" else None
        if f"`{name}`" not in text and name not in text and not (short and f"`{short}`" in text):
            missing.append(str(rel))
    assert missing == []


def _top_imports(path: Path) -> set:
    """The modules a file imports (at any depth of its code), by their absolute names."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = "tipcli" + (f".{node.module}" if node.module else "")
                found |= {f"{base}.{a.name}" if not node.module else base for a in node.names}
            else:
                found.add(node.module or "")
    return found


def test_the_command_line_imports_only_the_api():
    """cli.py parses options, prints and maps errors to exit codes: every command's work is a
    function of tipcli.api (its own typer helpers, cli_coercion, beside it)."""
    allowed_tipcli = {"tipcli.api", "tipcli.cli_coercion"}
    stdlib = {"__future__", "signal", "sys", "contextlib", "pathlib", "typing"}
    imports = _top_imports(ROOT / "cli.py")
    ours = {m for m in imports if m.split(".")[0] == "tipcli"}
    others = {m.split(".")[0] for m in imports - ours}
    assert ours == allowed_tipcli, ours
    assert others <= stdlib | {"typer", "rich"}, others - stdlib
    assert "tipcli.api" in ours


def test_the_api_finds_every_name_in_one_table():
    """tipcli.api imports no use case at import time (only the light errors module) and every
    name of its table resolves."""
    import tipcli.api as api

    assert _top_imports(ROOT / "api.py") & {m for m in _modules()} <= {"tipcli.common.errors"}
    for name in api.TABLE:
        assert getattr(api, name) is not None, name
    import inspect

    for name in ("simulate", "steady", "fit", "work_precision", "parameter_sweep", "infer", "outline",
                 "anisotropy", "paper", "check", "explain", "load"):
        parameters = inspect.signature(getattr(api, name)).parameters
        assert not set(parameters) & {"set", "open", "input", "type", "id", "range", "zip"}, name


# docs/architecture.md's layers, bottom up: a module imports only its own layer and those below. A
# layer is one or a few packages; the modules at the top of tipcli/ are the faces (and _version).
LAYERS = [
    ("shared leaves", {"tipcli.common", "tipcli._version"}),
    ("core", {"tipcli.core"}),
    ("extension registries", {"tipcli.extensions"}),
    ("output", {"tipcli.output"}),
    ("scenario", {"tipcli.scenario"}),
    ("run", {"tipcli.running"}),
    ("studies", {"tipcli.accuracy", "tipcli.fitting", "tipcli.sweep", "tipcli.analysis"}),
    ("use cases", {"tipcli.usecases", "tipcli.paper"}),
    ("faces", {"tipcli", "tipcli.api", "tipcli.cli", "tipcli.cli_coercion", "tipcli.launch", "tipcli.__main__",
               "tipcli.plugins"}),
]


def rank(module: str) -> int:
    """The layer of ``module``: its package's, for a module inside a subpackage."""
    parts = module.split(".")
    for name in (".".join(parts[:2]), module):
        for i, (_, members) in enumerate(LAYERS):
            if name in members:
                return i
    raise KeyError(f"{module} is in no layer of docs/architecture.md")


def test_every_module_is_in_a_layer_and_imports_none_above_it():
    upward = []
    for module, targets in graph().items():
        upward += [f"{module} ({LAYERS[rank(module)][0]}) imports {t} ({LAYERS[rank(t)][0]})"
                   for t in sorted(targets) if rank(t) > rank(module)]
    assert upward == []


def test_the_layer_check_finds_an_import_from_above():
    assert rank("tipcli.core.spectral") < rank("tipcli.scenario.build") < rank("tipcli.usecases.run")
    with pytest.raises(KeyError):
        rank("tipcli.somewhere_new")


def test_only_the_faces_sit_at_the_top_of_the_package():
    top = {m for m in _modules() if m.count(".") <= 1 and not (ROOT / f"{m.split('.')[-1]}").is_dir()}
    faces = dict(LAYERS)["faces"] | {"tipcli._version"}
    assert top - faces == set(), sorted(top - faces)
    for layer, members in LAYERS[:-1]:
        for m in members - {"tipcli._version"}:
            assert (ROOT / m.split(".")[1] / "__init__.py").is_file(), (layer, m)


def test_docs_architecture_md_names_every_layer_and_its_members():
    text = (ROOT.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    for layer, members in LAYERS:
        assert f"| {layer} |" in text, layer
        for m in members - {"tipcli"}:
            short = m.split(".", 1)[1]
            shown = f"`{short}.py`" if (ROOT / f"{short}.py").exists() else f"`{short}/`"
            assert shown in text, (layer, shown)
