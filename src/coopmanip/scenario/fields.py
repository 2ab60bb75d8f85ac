"""The scenario's fields as a user reads them (``coopmanip schema [SECTION]``), and the names a
misspelt field could have meant ("did you mean").

Everything comes from the pydantic models themselves (the one definition of each option), so
a new field or kind is listed the day it is added. Units are read off the field names' suffixes
(``_s`` seconds, ``_m`` metres, ``_nm`` newton metres, ...), the convention of every model here.
"""

from __future__ import annotations

import typing
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from ..config import did_you_mean
from ..errors import ConfigError

#: name suffix -> unit, longest first
UNITS = (
    ("_nm_per_s", "N m/s"),
    ("_per_s", "1/s"),
    ("_nms", "N m s/rad"),
    ("_kgm2", "kg m^2"),
    ("_rad_s", "rad/s"),
    ("_m_s", "m/s"),
    ("_nm", "N m"),
    ("_kg", "kg"),
    ("_rad", "rad"),
    ("_hz", "Hz"),
    ("_s", "s"),
    ("_m", "m"),
)


def unit_of(name: str) -> str:
    return next((u for suffix, u in UNITS if name.endswith(suffix)), "")


def _models(ann: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation admits (through Optional, unions, lists, dicts and
    Annotated registries)."""
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return [ann]
    out: list[type[BaseModel]] = []
    for a in typing.get_args(ann):
        out += _models(a)
    return out


def _kind(model: type[BaseModel]) -> str | None:
    f = model.model_fields.get("kind")
    return None if f is None or not isinstance(f.default, str) else f.default


def _type_name(ann: Any) -> str:
    text = str(ann) if not isinstance(ann, type) else ann.__name__
    for junk in ("typing.", "coopmanip.", "<class '", "'>"):
        text = text.replace(junk, "")
    text = text.replace(" | ", " or ")  # (a Markdown table cell)
    return text if len(text) <= 40 else text[:37] + "..."


def _default(field: Any) -> str:
    if field.default is not PydanticUndefined:
        return repr(field.default)
    if field.default_factory is not None:
        try:
            return repr(field.default_factory())
        except Exception:  # a factory that needs a context: say so
            return "(computed)"
    return "(required)"


def bounds_of(field: Any) -> str:
    """The field's bounds as its validator enforces them ("> 0, <= 0.9"; "" when it has none),
    read off pydantic's constraint metadata (the one definition)."""
    parts = []
    for c in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            v = getattr(c, attr, None)
            if v is not None:
                parts.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
        if getattr(c, "min_length", None):
            parts.append(f"at least {c.min_length} items")
    return ", ".join(parts)


def section_models(section: str | None) -> list[type[BaseModel]]:
    """The models of a dotted section of the scenario (None: the scenario itself)."""
    from .schema import Scenario

    models: list[type[BaseModel]] = [Scenario]
    if not section:
        return models
    for part in section.split("."):
        nxt: list[type[BaseModel]] = []
        for m in models:
            if part.isdigit():
                nxt.append(m)
            elif part in m.model_fields:
                nxt += _models(m.model_fields[part].annotation)
        if not nxt:
            names = sorted({n for m in models for n in m.model_fields})
            raise ConfigError(
                "schema", section, f"a section of the scenario{did_you_mean(part, names)}"
            )
        models = list(dict.fromkeys(nxt))
    return models


def describe(section: str | None = None, kind: str | None = None) -> str:
    """A table of every field of the section: name, type, default, unit, bounds, description; one
    table per kind where the section is a registry (controller, plant, disturbances, ...)."""
    models = section_models(section)
    if kind is not None:
        kinds = [_kind(m) for m in models]
        if kind not in kinds:
            raise ConfigError(
                "--kind", kind, f"one of {[k for k in kinds if k]}{did_you_mean(kind, kinds)}"
            )
        models = [m for m in models if _kind(m) == kind]
    out = []
    for m in models:
        title = section or "scenario"
        if _kind(m):
            title += f" (kind: {_kind(m)})"
        out += [f"## {title}", "", "| field | type | default | unit | bounds | description |",
                "|---|---|---|---|---|---|"]  # fmt: skip
        for name, f in m.model_fields.items():
            desc = (f.description or "").replace("\n", " ").replace("|", "/")
            sub = _models(f.annotation)
            where = f"{section}.{name}" if section else name
            if sub:  # a section of its own: listed by `coopmanip schema <where>`
                tags = [k for x in sub if (k := _kind(x))]
                typ = f"section ({', '.join(tags)})" if len(tags) > 1 else "section"
                default = "(required)" if f.is_required() else f"`coopmanip schema {where}`"
            else:
                typ, default = _type_name(f.annotation), _default(f)
            out.append(
                f"| {name} | {typ} | {default} | {unit_of(name)} | {bounds_of(f)} | {desc} |"
            )
        out.append("")
    return "\n".join(out)


def sections(section: str | None = None) -> list[str | None]:
    """Every section of the scenario reachable from ``section`` (None: the scenario itself),
    depth first in field order: the sections ``coopmanip schema`` can list."""
    out: list[str | None] = [section]
    for m in section_models(section):
        for name, f in m.model_fields.items():
            if _models(f.annotation):
                child = f"{section}.{name}" if section else name
                if child not in out:
                    out += [c for c in sections(child) if c not in out]
    return list(dict.fromkeys(out))


def reference() -> str:
    """The whole scenario reference: every section's tables (``describe``), as the manual's
    scenario-reference page publishes it (coopmanip.experiments.publish, block ``schema``)."""
    return "\n".join(describe(sec) for sec in sections()).strip()


def allowed_at(loc: tuple[Any, ...], data: Any) -> list[str]:
    """The field names the scenario allows where loc (a pydantic error location without its
    last part) points, the kind of each registry block read from data."""
    from .schema import Scenario

    models: list[type[BaseModel]] = [Scenario]
    node = data
    for part in loc:
        if isinstance(part, int) or str(part).isdigit():
            node = node[int(part)] if isinstance(node, list) and int(part) < len(node) else None
            continue
        nxt: list[type[BaseModel]] = []
        for m in models:
            if part in m.model_fields:
                nxt += _models(m.model_fields[part].annotation)
        if not nxt:  # a union's tag in the location: keep the models of that kind
            tagged = [m for m in models if _kind(m) == part]
            models = tagged or models
            continue
        node = node.get(part) if isinstance(node, dict) else None
        kind = node.get("kind") if isinstance(node, dict) else None
        models = [m for m in nxt if kind is None or _kind(m) in (None, kind)] or nxt
    return sorted({n for m in models for n in m.model_fields})
