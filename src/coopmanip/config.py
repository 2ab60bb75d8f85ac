"""The base of every configuration model (scenario files, controller, plant and disturbance
kinds): frozen pydantic models that forbid unknown keys, so that a misspelt or inapplicable
option is an error naming its dotted field, never silently ignored."""

from __future__ import annotations

import re
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError

from .errors import ConfigError


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Checked(Strict):
    """A Strict model whose direct construction (``Model(**kw)`` in Python, not through a
    scenario file) raises ConfigError too, with ``field_prefix`` before the field's name."""

    field_prefix: ClassVar[str] = ""  # overridden per class

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise config_error(exc, data, type(self).field_prefix) from None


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
    m = re.match(r"([A-Za-z_][\w.]*?)(?: = [^:]*)?: (.*)$", msg, re.S)
    if m:
        loc, msg = m.group(1), m.group(2)
        value = lookup(data, loc)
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
