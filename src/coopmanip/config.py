"""The base of every configuration model (scenario files, controller, plant and disturbance
kinds): frozen pydantic models that forbid unknown keys, so that a misspelt or inapplicable
option is an error naming its dotted field, never silently ignored."""

from __future__ import annotations

import re
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from .errors import ConfigError


class Strict(BaseModel):
    """Frozen, no unknown keys, no NaN or infinite number, and no YAML boolean taken for a
    number (``true`` is not 1)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for name, f in cls.model_fields.items():
                v = data.get(name)
                if isinstance(v, bool) and _numeric(f.annotation):
                    raise ValueError(f"{name}: a number, not the boolean {str(v).lower()}")
        return data


def _numeric(ann: Any) -> bool:
    import typing

    if ann in (int, float):
        return True
    return any(a in (int, float) for a in typing.get_args(ann)) and bool not in typing.get_args(ann)


def did_you_mean(word: Any, candidates: list[Any]) -> str:
    """' (did you mean X?)' for the closest candidates (or those it begins), or ''."""
    import difflib

    names = [str(c) for c in candidates if c]
    close = difflib.get_close_matches(str(word), names, n=2, cutoff=0.6)
    if not close:
        close = [c for c in names if c.startswith(str(word))][:2]
    return f" (did you mean {' or '.join(close)}?)" if close else ""


def config_error(exc: ValidationError, data: Any, source: str) -> ConfigError:
    """The first error of a pydantic ValidationError as ConfigError(dotted field, value, what is
    allowed), the field prefixed by ``source``. A check across fields starts its message with
    the dotted field it is about, from the top of ``data`` ("controller.gains_b: ..."): it is
    reported under that field, with that field's value. Union tags (a kind's name that pydantic
    puts in the location) are left out of the field."""
    err = exc.errors()[0]
    loc = _clean_loc(data, [x for x in err["loc"] if not str(x).startswith("function-")])
    msg = err["msg"].removeprefix("Value error, ")
    value = err.get("input")
    if err["type"] == "missing":  # name the field that is missing, not its parent
        where = _clean_loc(data, [x for x in err["loc"][:-1] if not str(x).startswith("function-")])
        loc = ".".join(x for x in (where, str(err["loc"][-1])) if x)
        return ConfigError(".".join(x for x in (source, loc) if x), "(missing)", "a required field")
    if err["type"] == "union_tag_invalid":  # an unknown kind: name the kind field
        ctx = err.get("ctx", {})
        loc = f"{loc}.kind" if loc else "kind"
        value = ctx.get("tag", value)
        tags = [t.strip(" '") for t in str(ctx.get("expected_tags", "")).split(",")]
        msg = f"one of the kinds {ctx.get('expected_tags', '')}{did_you_mean(value, tags)}"
    m = re.match(r"([A-Za-z_][\w.]*?)(?: = ([^:]*))?: (.*)$", msg, re.S)
    if m:  # a dotted field from the top of data, or else from where the error is
        inner, stated, msg = m.group(1), m.group(2), m.group(3)
        nested = f"{loc}.{inner}" if loc else inner
        loc = nested if lookup(data, inner) == "?" and lookup(data, nested) != "?" else inner
        value = lookup(data, loc)
        if value == "?" and stated is not None:  # a default the user did not write
            value = stated
    field = ".".join(x for x in (source, loc) if x)
    return ConfigError(field, value, msg)


def _clean_loc(data: Any, loc: list[Any]) -> str:
    node, out = data, []
    for part in loc:
        if (
            isinstance(node, dict)
            and isinstance(part, str)
            and part not in node
            and node.get("kind", part) == part
        ):
            continue  # a union's tag
        out.append(str(part))
        if isinstance(node, dict):
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            node = None
    return ".".join(out)


def lookup(data: Any, dotted: str) -> Any:
    """The value at a dotted path of nested dicts/lists, or "?" when there is none."""
    node = data
    for part in dotted.split("."):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        else:
            return "?"
    return node


def kind_of(value: Any, default: str) -> str:
    """The tag of a registry block: its ``kind`` (the default kind when absent). pydantic then
    refuses a tag that is not a registered kind, listing those that are."""
    return str(value.get("kind", default) if isinstance(value, dict) else value.kind)


def registered(union: Any) -> dict[str, Any]:
    """{kind: config model} of a registry's tagged union (Annotated[A | B, Discriminator])."""
    import typing

    return {
        typing.get_args(a)[1].tag: typing.get_args(a)[0]
        for a in typing.get_args(typing.get_args(union)[0])
    }


def lookup_kind(table: dict[str, Any], kind: str, field: str) -> Any:
    """table[kind], or a ConfigError naming the field and listing the kinds that exist."""
    if kind not in table:
        raise ConfigError(field, kind, f"one of {sorted(table)}")
    return table[kind]
