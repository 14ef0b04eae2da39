"""The committed .pyi stubs of serpentine._core are what the compiled module has, for every
submodule (scripts/stubs.sh regenerates them): a stub that lacks a name, still names a removed
one, lacks a submodule, or has a class whose members differ from the compiled class is stale."""

import ast
from pathlib import Path

import pytest

import serpentine
from serpentine import _core

STUBS = Path(serpentine.__file__).parent / "_core"
_MODULE = type(_core)


def _submodules(module, prefix=""):
    """Every compiled submodule, as (dotted name relative to _core, module)."""
    yield prefix, module
    for name in dir(module):
        child = getattr(module, name)
        if not name.startswith("_") and isinstance(child, _MODULE):
            yield from _submodules(child, f"{prefix}.{name}" if prefix else name)


COMPILED = dict(_submodules(_core))


def _stub_path(submodule: str) -> Path:
    return STUBS / ("__init__.pyi" if not submodule else submodule.replace(".", "/") + ".pyi")


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text())


def _stub_names(tree: ast.Module, path: Path) -> set[str]:
    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "__all__":
            return set(ast.literal_eval(node.value))
    raise AssertionError(f"{path} has no __all__")


def _public(module) -> set[str]:
    return {n for n in dir(module) if not n.startswith("_") and not isinstance(getattr(module, n), _MODULE)}


def _stub_classes(tree: ast.Module) -> dict[str, set[str]]:
    """Public members every stub class names (methods, properties, attributes, nested classes)."""
    classes = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef | ast.ClassDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets if isinstance(t, ast.Name))
            classes[node.name] = {m for m in members if not m.startswith("_")}
    return classes


def _compiled_members(cls) -> set[str]:
    """Public members a compiled class defines itself (not those of object or pybind11's base)."""
    inherited = set()
    for base in cls.__mro__[1:]:
        inherited |= set(vars(base))
    own = set()
    for klass in cls.__mro__:
        if klass.__module__ == "builtins" or klass.__name__ == "pybind11_object":
            continue
        own |= set(vars(klass))
    return {m for m in own if not m.startswith("_") and (m not in inherited or m in vars(cls))}


def test_every_stub_is_of_a_compiled_module():
    stubs = {str(p.relative_to(STUBS).with_suffix("")).replace("/", ".") for p in STUBS.rglob("*.pyi")}
    expected = {name or "__init__" for name in COMPILED}
    assert stubs == expected, "stubs differ from the compiled submodules: run scripts/stubs.sh"


@pytest.mark.parametrize("submodule", sorted(COMPILED), ids=lambda s: s or "_core")
def test_stub_names_what_the_compiled_module_has(submodule):
    module = COMPILED[submodule]
    stub = _stub_path(submodule)
    assert stub.exists(), f"missing {stub}: run scripts/stubs.sh"
    tree = _tree(stub)
    names = _stub_names(tree, stub)
    submodules = {n for n in dir(module) if not n.startswith("_") and isinstance(getattr(module, n), _MODULE)}
    public = _public(module) | submodules
    assert not public - names, f"{stub.name} lacks {sorted(public - names)}: run scripts/stubs.sh"
    assert not names - public, f"{stub.name} still names {sorted(names - public)}: run scripts/stubs.sh"


@pytest.mark.parametrize("submodule", sorted(COMPILED), ids=lambda s: s or "_core")
def test_stub_classes_have_the_compiled_members(submodule):
    module = COMPILED[submodule]
    stub = _stub_path(submodule)
    classes = _stub_classes(_tree(stub))
    for name in sorted(_public(module)):
        cls = getattr(module, name)
        if not isinstance(cls, type):
            continue
        assert name in classes, f"{stub.name} has no class {name}: run scripts/stubs.sh"
        compiled = _compiled_members(cls)
        missing, stale = compiled - classes[name], classes[name] - compiled
        assert not missing, f"{stub.name}: {name} lacks {sorted(missing)}: run scripts/stubs.sh"
        assert not stale, f"{stub.name}: {name} still names {sorted(stale)}: run scripts/stubs.sh"


def test_package_is_typed():
    assert (Path(serpentine.__file__).parent / "py.typed").exists()
