"""The stubs (_core.pyi) and the extension name the same things: nothing missing, nothing stale."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import backstep
from backstep import _core

STUB = Path(backstep.__file__).with_name("_core.pyi")


def _stub_tree():
    assert STUB.is_file(), f"{STUB} is not installed with the package"
    return ast.parse(STUB.read_text(encoding="utf-8"))


def _names(body):
    names = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    names[t.id] = node
    return names


def test_stubs_name_every_public_name():
    stub = _names(_stub_tree().body)
    public = {n for n in dir(_core) if not n.startswith("_")}
    missing = sorted(public - set(stub))
    assert not missing, f"_core.pyi lacks {missing}: regenerate it (see bindings/README.md)"


def test_stubs_name_every_member_of_every_class():
    stub = _names(_stub_tree().body)
    missing = []
    for name in dir(_core):
        obj = getattr(_core, name)
        if name.startswith("_") or not inspect.isclass(obj) or not isinstance(stub.get(name), ast.ClassDef):
            continue
        members = set(_names(stub[name].body))
        for attr in vars(obj):
            if not attr.startswith("_") and attr not in members:
                missing.append(f"{name}.{attr}")
    assert not missing, f"_core.pyi lacks {missing}"


def test_every_stub_name_is_in_the_extension():
    """The other direction: a name the stubs promise but the module lacks (removed or renamed) is stale."""
    stub = _names(_stub_tree().body)
    stale = sorted(n for n in stub if not n.startswith("_") and not hasattr(_core, n))
    assert not stale, f"_core.pyi names {stale}, which backstep._core does not have: regenerate it"


def test_every_stub_member_is_in_its_class():
    stub = _names(_stub_tree().body)
    stale = []
    for name, node in stub.items():
        if name.startswith("_") or not isinstance(node, ast.ClassDef) or not hasattr(_core, name):
            continue
        cls = getattr(_core, name)
        for attr in _names(node.body):
            if not attr.startswith("_") and not hasattr(cls, attr):
                stale.append(f"{name}.{attr}")
    assert not stale, f"_core.pyi names {stale}, which the classes do not have: regenerate it"


def test_package_reexports_the_extension():
    for name in dir(_core):
        if not name.startswith("_"):
            assert hasattr(backstep, name), name
    assert (Path(backstep.__file__).parent / "py.typed").is_file()
