"""Every public function and class of the Python API has a numpydoc docstring (issue 30).

The names checked are those of ``tipcli.__all__`` and ``tipcli.api.TABLE``, the public methods
of their classes, and the functions of
``tipcli.plugins`` (the plugin API). Each has a one-line summary, a ``Parameters`` section that
names every parameter of its signature (``self`` and ``*args``/``**kwargs`` catch-alls aside) and
nothing else, and a ``Returns`` section (``Yields`` for a generator) where it returns something.
"""
from __future__ import annotations

import ast
import inspect
import re
import textwrap

import pytest

import tipcli
import tipcli.api
import tipcli.plugins

CATCH_ALLS = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)


def _sections(doc: str) -> dict[str, list[str]]:
    """A numpydoc docstring's sections: title -> its lines (the summary under "")."""
    lines = doc.splitlines()
    sections: dict[str, list[str]] = {"": []}
    title = ""
    i = 0
    while i < len(lines):
        if i + 1 < len(lines) and lines[i].strip() and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            title = lines[i].strip()
            sections[title] = []
            i += 2
            continue
        sections[title].append(lines[i])
        i += 1
    return sections


def _documented_parameters(lines: list[str]) -> list[str]:
    """The names a Parameters section gives: its unindented lines, ``name : type`` or ``a, b : type``."""
    names = []
    for line in lines:
        if line.strip() and not line[0].isspace():
            names += [n.strip().lstrip("*") for n in line.split(" : ")[0].split(",")]
    return names


def _returns_something(fn) -> bool:
    """Whether ``fn`` returns a value: by its annotation, else by a ``return <value>`` of its own."""
    annotation = inspect.signature(fn).return_annotation
    if annotation is not inspect.Signature.empty:
        return annotation not in (None, "None")
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    body = tree.body[0]

    def returns(node) -> bool:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                continue  # a nested function's returns are its own
            if isinstance(child, ast.Return) and child.value is not None and not (
                    isinstance(child.value, ast.Constant) and child.value.value is None):
                return True
            if returns(child):
                return True
        return False

    return returns(body)


def problems(obj) -> list[str]:
    """What ``obj``'s docstring lacks, as sentences (empty when it is complete)."""
    doc = inspect.getdoc(obj)
    if not doc:
        return ["no docstring"]
    found = []
    summary = "\n".join(_sections(doc)[""]).strip().split("\n\n")[0]
    if not summary or "\n" in summary:
        found.append("the summary is not one line")
    sections = _sections(doc)
    wanted = [p.name for p in inspect.signature(obj).parameters.values()
              if p.name not in ("self", "cls") and p.kind not in CATCH_ALLS]
    catch_alls = {p.name for p in inspect.signature(obj).parameters.values() if p.kind in CATCH_ALLS}
    if wanted and "Parameters" not in sections:
        found.append(f"no Parameters section (parameters: {', '.join(wanted)})")
    given = _documented_parameters(sections.get("Parameters", []))
    for name in wanted:
        if name not in given:
            found.append(f"parameter {name!r} is not in its Parameters section")
    for name in given:
        if name not in wanted and name not in catch_alls:
            found.append(f"its Parameters section names {name!r}, which is not a parameter")
    if not inspect.isclass(obj):
        fn = inspect.unwrap(obj)
        if inspect.isgeneratorfunction(fn):
            if "Yields" not in sections:
                found.append("a generator without a Yields section")
        elif _returns_something(fn) and "Returns" not in sections:
            found.append("it returns something but has no Returns section")
    return found


def _api_names() -> dict[str, object]:
    """name -> object of every public name of tipcli and tipcli.api (functions and classes)."""
    names = {("open_run" if n == "open" else n) for n in tipcli.__all__ if not n.startswith("_")}
    names |= {n for n in tipcli.api.TABLE if not n.startswith("_")}
    out = {}
    for name in sorted(names - {"__version__"}):
        obj = getattr(tipcli.api, name, None) or getattr(tipcli, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            out[name] = obj
    return out


def _checked() -> dict[str, object]:
    out = {}
    for name, obj in _api_names().items():
        out[name] = obj
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                # a method defined in the class (not a field's default, such as Messages.err)
                own = inspect.isfunction(value) and value.__qualname__ == f"{obj.__qualname__}.{attr}"
                if own and not attr.startswith("_"):
                    out[f"{name}.{attr}"] = value
    for name in tipcli.plugins.__all__:
        obj = getattr(tipcli.plugins, name)
        if inspect.isfunction(obj):  # wherever it is defined: the plugin face is what plugin authors read
            out[f"plugins.{name}"] = obj
    return out


CHECKED = _checked()


def test_the_names_checked_are_the_api():
    # the main entry points, a class and its methods, the plugin API: none of them slips out of the check
    for name in ("load", "simulate", "steady", "fit", "parameter_sweep", "open_run", "movie", "Result",
                 "Result.write", "SteadyResult", "Messages", "plugins.load_file", "plugins.unloaded", "plugins.register_profile",
                 "plugins.register_stop_rule", "plugins.register_scheme", "plugins.with_unit"):
        assert name in CHECKED, name
    assert len(CHECKED) >= 35


@pytest.mark.parametrize("name", sorted(CHECKED))
def test_each_public_name_has_its_numpydoc_sections(name):
    assert problems(CHECKED[name]) == [], f"{name}: {problems(CHECKED[name])}"


@pytest.mark.parametrize("name", ["load", "simulate", "steady", "fit", "parameter_sweep", "open_run", "movie"])
def test_the_main_entry_points_have_examples(name):
    assert "Examples" in _sections(inspect.getdoc(CHECKED[name]))


# the check itself: each of these docstrings lacks something, and it is found


def _complete(a, b=1):
    """Add.

    Parameters
    ----------
    a, b : float
        The numbers (m).

    Returns
    -------
    float
        Their sum (m).
    """
    return a + b


def _a_parameter_undocumented(a, b, **old):
    """Add.

    Parameters
    ----------
    a : float
        A number.

    Returns
    -------
    float
        Their sum.
    """
    return a + b


def _no_returns(a):
    """Double.

    Parameters
    ----------
    a : float
        A number.
    """
    return 2 * a


def _stale(a):
    """Nothing.

    Parameters
    ----------
    a : float
        A number.
    gone : int
        A parameter that was removed.
    """


def _generator(n: int):
    """Count.

    Parameters
    ----------
    n : int
        How far.

    Returns
    -------
    int
        Each number.
    """
    yield from range(n)


def _summary_on_two_lines():
    """A summary that runs
    on to a second line."""


def test_the_check_finds_what_a_docstring_lacks():
    assert problems(_complete) == []
    assert problems(_a_parameter_undocumented) == ["parameter 'b' is not in its Parameters section"]
    assert problems(_no_returns) == ["it returns something but has no Returns section"]
    assert problems(_stale) == ["its Parameters section names 'gone', which is not a parameter"]
    assert problems(_generator) == ["a generator without a Yields section"]
    assert problems(_summary_on_two_lines) == ["the summary is not one line"]
    assert problems(lambda x: x) == ["no docstring"]
