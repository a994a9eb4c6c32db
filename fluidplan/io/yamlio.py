"""YAML with line numbers: every key path of a document knows its line.

PyYAML's ``safe_load`` forgets where things were.  We compose the node tree
once, construct plain Python values from it, and keep a ``{key path: line}``
index so that a validator can say *which line* holds a bad value.  Duplicate
keys, which PyYAML silently merges, are refused.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError

__all__ = ["YamlDoc", "load_yaml", "read_text", "format_key"]

KeyPath = tuple  # of str | int


def format_key(path: KeyPath) -> str:
    """``("robots", 1, "shape")`` -> ``"robots[1].shape"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


@dataclass
class YamlDoc:
    """A parsed YAML document with the line of every key path (1-based)."""

    data: Any
    path: Path
    lines: dict = field(default_factory=dict)

    def line(self, key: KeyPath) -> int | None:
        """The line of ``key``, or of its nearest ancestor that has one."""
        key = tuple(key)
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key[:-1]
        return self.lines.get((), None)

    def error(self, cls, message: str, key: KeyPath = (), **kw) -> InputError:
        """An error of class ``cls`` pointing at ``key`` in this file."""
        return cls(message, path=self.path, line=self.line(key),
                   key=format_key(key) or None, **kw)


def read_text(path: Path, error_cls, what: str) -> str:
    """Read a text file or raise ``error_cls`` naming it (missing, a folder, binary...)."""
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error_cls(f"{what} not found", path=path) from None
    except IsADirectoryError:
        raise error_cls(f"{what} is a directory, not a file", path=path) from None
    except OSError as exc:
        raise error_cls(f"cannot read {what}: {exc.strerror or exc}", path=path) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error_cls(f"{what} is not UTF-8 text (byte {exc.start})", path=path) from None


def _index(node: yaml.Node, prefix: KeyPath, lines: dict, doc_path: Path, error_cls) -> None:
    lines[prefix] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        seen: dict = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise error_cls("mapping keys must be plain scalars", path=doc_path,
                                line=key_node.start_mark.line + 1)
            key = key_node.value
            if key in seen:
                raise error_cls(
                    f"duplicate key {key!r} (first on line {seen[key]})", path=doc_path,
                    line=key_node.start_mark.line + 1, key=format_key(prefix + (key,)))
            seen[key] = key_node.start_mark.line + 1
            _index(value_node, prefix + (key,), lines, doc_path, error_cls)
            lines[prefix + (key,)] = key_node.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _index(item, prefix + (i,), lines, doc_path, error_cls)


def load_yaml(path: str | Path, error_cls=InputError, what: str = "YAML file") -> YamlDoc:
    """Parse one YAML document, keeping line numbers; syntax errors name the line."""
    path = Path(path)
    text = read_text(path, error_cls, what)
    if not text.strip():
        raise error_cls(f"{what} is empty", path=path)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or "invalid YAML"
        ctx = exc.context_mark
        if exc.context and ctx is not None and ctx.line + 1 != line:
            # e.g. an unclosed bracket: say where it was opened, too
            problem += f" ({exc.context} on line {ctx.line + 1})"
        raise error_cls(f"YAML syntax error: {problem}", path=path, line=line) from None
    except yaml.YAMLError as exc:
        raise error_cls(f"YAML error: {exc}", path=path) from None
    if node is None:
        raise error_cls(f"{what} is empty", path=path)
    lines: dict = {}
    _index(node, (), lines, path, error_cls)
    try:
        data = yaml.SafeLoader(text).construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise error_cls(f"YAML error: {exc.problem}", path=path,
                        line=mark.line + 1 if mark else None) from None
    except (yaml.YAMLError, ValueError, TypeError) as exc:
        raise error_cls(f"YAML error: {exc}", path=path) from None
    return YamlDoc(data=data, path=path, lines=lines)
