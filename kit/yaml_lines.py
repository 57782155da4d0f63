"""The one way the project reads a YAML file a user may have written.

PyYAML's SafeLoader is safe against code, not against size or shape: an
alias bomb ("billion laughs") expands a 1 kB file into gigabytes, a few
hundred nested brackets overflow Python's stack, and a key given twice
silently keeps the last value.  Every loader here (tree, scenario, scene,
faults, dialogue) goes through :func:`parse_yaml`, which refuses all of
that with one line naming the file and the line:

- aliases (``*name``) are not allowed at all (no shipped file needs one);
- nesting deeper than :data:`MAX_DEPTH` and files over :data:`MAX_BYTES`;
- a mapping key given twice, or a key that is a list or mapping.

:func:`parse_located` also gives the line of every value, so a schema's
error (kit/schema.py) can name the line of its field.

The text is scanned and parsed by libyaml (PyYAML's C parser) when it is
there, and composed and checked in Python as before: the checks above are
the same, and reading the 640 kB speech calibration takes 0.02 s instead of
0.46 s (a run reads it at start).  Any error is reported by parsing again
in pure Python, so every refusal keeps its words and its line.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from kit.errors import InputError

MAX_DEPTH = 64
MAX_BYTES = 1_000_000


class _Checks:
    """No aliases, a depth bound, unique hashable keys: over any parser's events."""

    _depth = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, f"alias *{event.anchor} is not allowed; write the value out",
                                              event.start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH} levels",
                                                  self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if not isinstance(node, yaml.MappingNode):
            return super().construct_mapping(node, deep=deep)
        self.flatten_mapping(node)
        mapping = {}
        for key_node, value_node in node.value:
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(None, None, "a key must be a plain word or number, not a list or mapping",
                                                        key_node.start_mark) from None
            if key in mapping:
                raise yaml.constructor.ConstructorError(None, None, f"key {key!r} is given twice; keep one",
                                                        key_node.start_mark)
            mapping[key] = self.construct_object(value_node, deep=deep)
        return mapping


class _SafeLoader(_Checks, yaml.SafeLoader):
    """SafeLoader without aliases, with a depth bound, unique hashable keys and optional line marks."""


try:
    from yaml.cyaml import CParser as _CParser
except ImportError:                           # PyYAML built without libyaml: pure Python only
    _CParser = None


class _CSafeLoader(_Checks, yaml.composer.Composer, *((_CParser,) if _CParser else ()), yaml.constructor.SafeConstructor,
                   yaml.resolver.Resolver):
    """The same loader over libyaml's events (Python composes the nodes, so the checks above still run)."""

    def __init__(self, stream) -> None:
        _CParser.__init__(self, stream)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        yaml.composer.Composer.__init__(self)


WORD_BOOLEANS = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")


def _without_yes_no(loader: type) -> type:
    """A loader without the YAML 1.1 booleans yes/no/on/off, so ``trigger: yes`` stays a word."""
    words = type(f"_Word{loader.__name__.lstrip('_')}", (loader,), {})
    words.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    words.add_implicit_resolver("tag:yaml.org,2002:bool", WORD_BOOLEANS, list("tTfF"))
    return words


for _loader in (_SafeLoader, _CSafeLoader):
    _loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                            lambda loader, node: loader.construct_mapping(node, deep=True))
_WordLoader = _without_yes_no(_SafeLoader)
_CWordLoader = _without_yes_no(_CSafeLoader)


def _loaders(yes_no_words: bool) -> tuple[type, ...]:
    """The loaders to try in turn: libyaml's first (if there), then pure Python, which words every error."""
    python, fast = (_WordLoader, _CWordLoader) if yes_no_words else (_SafeLoader, _CSafeLoader)
    return (fast, python) if _CParser else (python,)


def parse_yaml(text: str, source: str, error: type[InputError] = InputError, yes_no_words: bool = False) -> object:
    """``text`` as YAML, or ``error`` with one line naming ``source`` (and the line) and what to do."""
    if len(text) > MAX_BYTES:
        raise error(f"{source}: {len(text)} characters; a file here is at most {MAX_BYTES} (is it the right file?)")
    *first, python = _loaders(yes_no_words)
    for loader in first:
        try:
            return yaml.load(text, Loader=loader)
        except (yaml.YAMLError, RecursionError):
            pass                                # the pure Python loader says what is wrong, in its words
    try:
        return yaml.load(text, Loader=python)
    except yaml.YAMLError as err:
        raise _yaml_error(err, source, error) from None
    except RecursionError:  # a bound above should make this unreachable; never a traceback all the same
        raise error(f"{source}: nested too deeply; flatten the YAML") from None


def parse_located(text: str, source: str, error: type[InputError] = InputError,
                  yes_no_words: bool = False) -> tuple[object, dict[tuple, int]]:
    """``text`` as YAML (through the same checks as :func:`parse_yaml`) and the line of every value.

    The second result maps a path of keys and list indices, e.g.
    ``("parts", "green_leg", "size", 1)``, to the line its key or item
    starts on (the whole document is ``()``), so a schema's error can name
    the line of the field it is about.
    """
    if len(text) > MAX_BYTES:
        raise error(f"{source}: {len(text)} characters; a file here is at most {MAX_BYTES} (is it the right file?)")
    *first, python = _loaders(yes_no_words)
    for loader in first:
        try:
            return _located(loader, text)
        except (yaml.YAMLError, RecursionError):
            pass                                # the pure Python loader says what is wrong, in its words
    try:
        return _located(python, text)
    except yaml.YAMLError as err:
        raise _yaml_error(err, source, error) from None
    except RecursionError:  # a bound above should make this unreachable; never a traceback all the same
        raise error(f"{source}: nested too deeply; flatten the YAML") from None


def _located(loader_class: type, text: str) -> tuple[object, dict[tuple, int]]:
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        data = None if node is None else loader.construct_document(node)
        lines: dict[tuple, int] = {}
        if node is not None:
            _note_lines(loader, node, (), node.start_mark.line + 1, lines)
        return data, lines
    finally:
        loader.dispose()


def _note_lines(loader, node, path: tuple, line: int, lines: dict[tuple, int]) -> None:
    lines[path] = line
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = loader.construct_object(key_node, deep=True)
                _note_lines(loader, value_node, path + (key,), key_node.start_mark.line + 1, lines)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _note_lines(loader, item, path + (index,), item.start_mark.line + 1, lines)


def _yaml_error(err: yaml.YAMLError, source: str, error: type[InputError]) -> InputError:
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    where = f":{mark.line + 1}" if mark else ""
    problem = getattr(err, "problem", None) or str(err).splitlines()[0]
    if isinstance(err, (yaml.constructor.ConstructorError, yaml.composer.ComposerError)):
        return error(f"{source}{where}: {problem}")
    return error(f"{source}{where}: YAML syntax error: {problem}; fix the YAML")


def read_text(path: str | Path, what: str = "file", error: type[InputError] = InputError) -> str:
    """The file as UTF-8 text, or ``error`` naming the file and what to do."""
    path = Path(path)
    try:
        if path.is_file() and path.stat().st_size > 4 * MAX_BYTES:
            raise error(f"{path}: {path.stat().st_size} bytes; a {what} is at most {MAX_BYTES} (is it the right file?)")
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such {what}; check the path") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder; give the path of a {what}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise error(f"{path}: cannot read this {what} ({err.__class__.__name__}); give a readable YAML file") from None


def read_yaml(path: str | Path, what: str = "file", error: type[InputError] = InputError,
              yes_no_words: bool = False) -> object:
    """The file's YAML through :func:`parse_yaml`."""
    return parse_yaml(read_text(path, what, error), str(path), error, yes_no_words=yes_no_words)
