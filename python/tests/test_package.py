"""The package as installed: one abi3 extension, typed (stubs and py.typed),
and a docstring on every public name."""

from __future__ import annotations

import inspect
from pathlib import Path

import esosmc


def test_abi3_extension_stubs_and_py_typed() -> None:
    files = {p.name for p in Path(esosmc.__file__).parent.iterdir()}
    assert {"py.typed", "_native.pyi", "__init__.py"} <= files
    assert any(f.startswith("_native.abi3.") for f in files), files


def test_every_public_name_has_a_docstring() -> None:
    missing = []
    for name in esosmc.__all__:
        obj = getattr(esosmc, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                # __slots__ members are described in their class's docstring.
                if attr.startswith("_") or inspect.ismemberdescriptor(value):
                    continue
                if not (getattr(value, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{attr}")
    assert not missing, missing
