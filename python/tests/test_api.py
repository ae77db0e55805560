"""The stubs and docstrings: what an editor completes and help() shows."""

import ast
import inspect
import pathlib

import meniscus

STUBS = pathlib.Path(meniscus.__file__).with_name("__init__.pyi")


def stub_names():
    tree = ast.parse(STUBS.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")
            }
        elif isinstance(node, ast.FunctionDef):
            top.add(node.name)
    return top, members


def test_the_stubs_list_what_the_module_has():
    top, members = stub_names()
    public = {n for n in meniscus.__all__ if not n.startswith("_") and not n.endswith("Error")}
    assert public == top, (public ^ top)
    for cls in ("Scenario", "Simulation", "Fracture"):
        real = {n for n in dir(getattr(meniscus, cls)) if not n.startswith("_")}
        assert members[cls] == real, (cls, members[cls] ^ real)


def test_every_public_item_has_a_docstring_and_a_signature():
    for name in meniscus.__all__:
        obj = getattr(meniscus, name)
        if name.startswith("_"):
            continue
        assert obj.__doc__ and obj.__doc__.strip(), name
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m in dir(obj):
                if not m.startswith("_"):
                    assert getattr(obj, m).__doc__, f"{name}.{m}"
    assert list(inspect.signature(meniscus.Simulation.step).parameters)[-1] == "n"
    assert "quick" in inspect.signature(meniscus.validate).parameters
    assert "GIL" in meniscus.Simulation.step.__doc__
