"""A griffe extension for the API reference: dataclass fields declared with ``param(...)``.

The package's records declare each field as ``name: float = param(default, unit=...,
doc=..., source=..., bounds=..., choices=...)`` (:func:`antagonist.validation.param`).
Read statically, the signature of such a record would show the ``param(...)`` calls as
defaults, and its fields would have no docstrings. This extension gives each such field
its real default (or none, if it is required) and a docstring made from its metadata:
the description, the unit, the allowed range (``Bounds.describe()``), the choices and
the source, read from the class itself, the same metadata the reference tables use.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib

import griffe

__all__ = ["ParamFields"]


def _field_metadata(class_path: str, name: str) -> dict | None:
    module_path, _, class_name = class_path.rpartition(".")
    try:
        cls = getattr(importlib.import_module(module_path), class_name)
        field = next(f for f in dataclasses.fields(cls) if f.name == name)
    except (ImportError, AttributeError, StopIteration, TypeError):
        return None
    return dict(field.metadata)


def field_docstring(meta: dict) -> str:
    """``"joint angle [rad]. Allowed: finite."`` and so on, from a field's metadata."""
    from antagonist.validation import Bounds

    unit = meta.get("unit") or ""
    parts = [(meta.get("doc") or "").strip() + (f" [{unit}]" if unit else "")]
    if meta.get("choices"):
        parts.append("One of " + ", ".join(f'`"{c}"`' for c in meta["choices"]))
    elif meta.get("bounds") is not None:
        parts.append(f"Allowed: {Bounds.describe(meta['bounds'])}")
    if meta.get("source"):
        parts.append(f"Source: {meta['source']}")
    return ". ".join(p.rstrip(".") for p in parts if p) + "."


class ParamFields(griffe.Extension):
    """Defaults and docstrings of ``param(...)`` fields (see the module's docstring)."""

    def on_attribute_instance(self, *, node, attr: griffe.Attribute, agent, **kwargs) -> None:
        if not isinstance(node, ast.AnnAssign) or not isinstance(node.value, ast.Call):
            return
        func = node.value.func
        if not (isinstance(func, ast.Name) and func.id == "param"):
            return
        call = node.value
        default = call.args[0] if call.args else next((k.value for k in call.keywords if k.arg == "default"), None)
        attr.value = None if default is None else griffe.safe_get_expression(default, parent=agent.current)
        meta = _field_metadata(agent.current.path, attr.name)
        if meta is None:  # not importable: read the literal keywords
            meta = {
                k.arg: k.value.value
                for k in call.keywords
                if k.arg in ("doc", "unit", "source") and isinstance(k.value, ast.Constant)
            }
        if attr.docstring is None:
            attr.docstring = griffe.Docstring(field_docstring(meta), parent=attr)
