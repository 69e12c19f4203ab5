"""The hand-kept stubs (_pneu.pyi) and the native module agree."""

from __future__ import annotations

import ast
from pathlib import Path

import pneu
from pneu import _pneu

STUB = Path(pneu.__file__).with_name("_pneu.pyi")
PRIVATE = {"FloatArray", "Axes", "Three", "ReferenceLike", "MeasurementLike", "ControllerLike",
           "RigLike", "LoadLike", "ReferenceSpec"}


def _is_field_property(f: ast.FunctionDef) -> bool:
    """A per-axis field declared as a property with an ``Axes`` setter."""
    return any(isinstance(d, ast.Attribute) and d.attr == "setter" for d in f.decorator_list)


def stub_tree():
    return ast.parse(STUB.read_text())


def test_stub_files_installed():
    assert STUB.exists()
    assert STUB.with_name("py.typed").exists()


def test_every_stub_name_exists_and_vice_versa():
    tree = stub_tree()
    names = set()
    classes = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names.add(node.name)
            classes[node.name] = node
        elif isinstance(node, ast.FunctionDef):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    public = {n for n in names if not n.startswith("_")} - PRIVATE
    runtime = {n for n in dir(_pneu) if not n.startswith("_")}
    assert public == runtime, (public ^ runtime)
    # Methods and properties of the classes.
    for cls_name, node in classes.items():
        if cls_name.startswith("_") or cls_name in PRIVATE:
            continue
        cls = getattr(_pneu, cls_name)
        inst_fields = {f.split(".")[0] for f in getattr(cls, "fields", lambda: {})()}
        for item in node.body:
            if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                # Configuration fields are properties in the stub (an array
                # read, a float or sequence written) and instance attributes
                # at run time.
                assert hasattr(cls, item.name) or item.name in inst_fields, \
                    f"{cls_name}.{item.name}"
            if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                n = item.target.id
                assert hasattr(cls, n) or n in inst_fields, f"{cls_name}.{n}"


def test_config_stub_fields_match():
    tree = stub_tree()
    by = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for cls_name in ("DiarcConfig", "PidConfig", "RigConfig", "ExtendedConfig"):
        declared = {i.target.id for i in by[cls_name].body
                    if isinstance(i, ast.AnnAssign) and isinstance(i.target, ast.Name)}
        declared |= {i.name for i in by[cls_name].body
                     if isinstance(i, ast.FunctionDef) and _is_field_property(i)}
        top = {f for f in getattr(pneu, cls_name).fields() if "." not in f}
        sections = {f.split(".")[0] for f in getattr(pneu, cls_name).fields() if "." in f}
        assert declared == top | sections, (cls_name, declared ^ (top | sections))
