"""Every public name of the backstep package has a docstring: the functions
and classes it exports (those of the extension included), their public
methods and properties, and the public functions and classes of its modules.
(Plain constants cannot carry one; the API reference is `make docs`.)"""

from __future__ import annotations

import enum
import importlib
import inspect
import re

import backstep

MODULES = ["backstep", "backstep.simulate", "backstep.figures", "backstep.compare", "backstep.report",
           "backstep.cli"]


# pybind11 writes the signature into every docstring, and an enum's values
# into the enum's: neither is documentation.
_SIGNATURE = re.compile(r"^\s*(\d+\.\s+)?[\w.]*\(.*\)(\s*->\s*.+)?\s*$")


def _has_doc(obj) -> bool:
    doc = inspect.getdoc(obj) or ""
    if doc.startswith("Members:"):
        return False
    doc = doc.split("\n\nMembers:")[0]
    text = [line for line in doc.splitlines()
            if line.strip() and not _SIGNATURE.match(line) and line.strip() != "Overloaded function."]
    return bool(text)


def _own_members(cls):
    """Public attributes defined on cls itself (not inherited from object or the pybind11 base)."""
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(cls, enum.EnumMeta) and name in cls.__members__:
            continue  # an enum's values are documented by the enum
        if isinstance(value, (staticmethod, classmethod)):
            value = value.__func__
        if callable(value) or isinstance(value, property) or type(value).__name__ in ("instancemethod",):
            yield name, value


def _public(module):
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, v in vars(module).items()
                 if not n.startswith("_") and getattr(v, "__module__", None) == module.__name__]
    return [(n, getattr(module, n)) for n in names]


def _undocumented():
    missing = []
    seen = set()
    for mod_name in MODULES:
        module = importlib.import_module(mod_name)
        if not _has_doc(module):
            missing.append(mod_name)
        for name, obj in _public(module):
            if not (inspect.isclass(obj) or inspect.isroutine(obj)):
                continue  # a constant or a type alias
            key = id(obj)
            if key in seen:
                continue
            seen.add(key)
            if not _has_doc(obj):
                missing.append(f"{mod_name}.{name}")
            if inspect.isclass(obj):
                for member, value in _own_members(obj):
                    target = value.fget if isinstance(value, property) and value.fget else value
                    if not (_has_doc(value) or _has_doc(target)):
                        missing.append(f"{mod_name}.{name}.{member}")
    return missing


def test_every_public_name_has_a_docstring():
    missing = _undocumented()
    assert not missing, (f"{len(missing)} public names have no docstring (bindings: the doc argument of "
                         f".def/.def_readwrite/py::class_; Python: a docstring):\n  " + "\n  ".join(missing))


def test_the_check_sees_the_extension():
    # The walk reaches the C++ classes and their members, not only the Python modules.
    assert "Plant" in backstep.__all__ and inspect.isclass(backstep.Plant)
    assert dict(_own_members(backstep.Plant)), "no members found on backstep.Plant"
