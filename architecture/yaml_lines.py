"""YAML loading that remembers on which line each mapping started.

Validation errors name the line, so a user can go straight to it.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import InputError

LINE_KEY = "__line__"


class _LineLoader(yaml.SafeLoader):
    def construct_mapping(self, node, deep=False):
        mapping = super().construct_mapping(node, deep=deep)
        mapping[LINE_KEY] = node.start_mark.line + 1
        return mapping


def load_yaml_with_lines(path: str | Path, what: str = "file", error: type[InputError] = InputError) -> object:
    """The file's YAML, each mapping carrying the line it started on."""
    return read_yaml(path, what, error, loader=_LineLoader)


def read_yaml(path: str | Path, what: str = "file", error: type[InputError] = InputError,
              loader: type[yaml.SafeLoader] = yaml.SafeLoader) -> object:
    """The file's YAML, or ``error`` with one line naming the file (and line) and what to do."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such {what}; check the path") from None
    except (OSError, UnicodeDecodeError) as err:
        raise error(f"{path}: cannot read this {what} ({err.__class__.__name__}); give a readable YAML file") from None
    try:
        return yaml.load(text, Loader=loader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f":{mark.line + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise error(f"{path}{where}: YAML syntax error: {problem}; fix the YAML") from None


def line_of(mapping: object) -> int | None:
    return mapping.get(LINE_KEY) if isinstance(mapping, dict) else None


def fields(mapping: dict) -> dict:
    return {key: value for key, value in mapping.items() if key != LINE_KEY}
