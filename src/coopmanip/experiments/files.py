"""Experiment files (campaigns, targets): a built-in by name or a YAML path, validated by its
pydantic model, every failure a ConfigError naming the file and what is allowed."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from ..config import config_error
from ..errors import ConfigError
from ..io import load_yaml
from ..saved import read_text

M = TypeVar("M", bound=BaseModel)


def builtin_names(folder: str) -> list[str]:
    """The built-in files of ``experiments/<folder>/`` (names without .yaml)."""
    here = resources.files(__package__).joinpath(folder)
    return sorted(p.name[:-5] for p in here.iterdir() if p.name.endswith(".yaml"))


def load_model_file(kind: str, name_or_path: str, folder: str, model: type[M]) -> M:
    """``name_or_path``: a YAML path, or the name of a built-in in ``experiments/<folder>/``;
    parsed and validated as ``model`` (``kind`` names the argument in errors)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ConfigError(kind, name_or_path, "no such file")
        text = read_text(p, "a YAML file")
    else:
        res = resources.files(__package__).joinpath(folder, f"{name_or_path}.yaml")
        if not res.is_file():
            raise ConfigError(
                kind, name_or_path, f"a YAML file or a built-in: {builtin_names(folder)}"
            )
        text = res.read_text()
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(kind, name_or_path, f"not valid YAML: {exc}") from None
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, data, str(name_or_path)) from None
