"""YAML with line numbers: every key path of a document knows its line.

PyYAML's ``safe_load`` forgets where things were.  We compose the node tree
once, construct plain Python values from it, and keep a ``{key path: line}``
index so that a validator can say *which line* holds a bad value.  Duplicate
keys, which PyYAML silently merges, are refused.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError
from .files import MiB, read_text

__all__ = ["YamlDoc", "load_yaml", "format_key", "MAX_YAML_BYTES"]

KeyPath = tuple  # of str | int
#: The largest YAML file read.  A scenario of thousands of robots is well under 1 MiB (many
#: starts belong in its start list); PyYAML composes about 0.3 MiB a second of flow
#: lists, so the cap also bounds the time a file can take to parse (~15 s).
MAX_YAML_BYTES = 4 * MiB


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


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, plus YAML 1.2's floats without a dot: ``1e-8``, ``5E3``.

    YAML 1.1 (PyYAML) reads ``tol: 1e-8`` as the *string* "1e-8", so a scenario
    saying so would be refused as "must be a number"; YAML 1.2, yaml-cpp (ROS)
    and every other modern parser read a number.  Quoted scalars stay strings.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def _index(root: yaml.Node, lines: dict, doc_path: Path, error_cls) -> None:
    """Record the line of every key path; refuse duplicate and non-scalar keys.

    Iterative, so deep nesting cannot overflow the stack, and each node is
    walked once: an alias is the node it names, so a "billion laughs" of
    nested aliases costs its text's size, not its expansion's.
    """
    stack: list[tuple[yaml.Node, KeyPath]] = [(root, ())]
    walked: set[int] = set()
    while stack:
        node, prefix = stack.pop()
        lines.setdefault(prefix, node.start_mark.line + 1)
        if id(node) in walked:
            continue
        walked.add(id(node))
        if isinstance(node, yaml.MappingNode):
            seen: dict = {}
            for key_node, _value in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise error_cls("mapping keys must be plain scalars", path=doc_path,
                                    line=key_node.start_mark.line + 1)
                key = key_node.value
                if key in seen:
                    raise error_cls(
                        f"duplicate key {key!r} (first on line {seen[key]})", path=doc_path,
                        line=key_node.start_mark.line + 1, key=format_key(prefix + (key,)))
                seen[key] = key_node.start_mark.line + 1
                lines[prefix + (key,)] = key_node.start_mark.line + 1
            # pushed in reverse so that nested keys are checked in document order
            stack.extend((v, prefix + (k.value,)) for k, v in reversed(node.value))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, prefix + (i,)) for i, item in reversed(
                list(enumerate(node.value))))


def load_yaml(path: str | Path, error_cls=InputError, what: str = "YAML file", *,
              limit: int = MAX_YAML_BYTES) -> YamlDoc:
    """Parse one YAML document, keeping line numbers; syntax errors name the line.

    Only a regular file of at most ``limit`` bytes is read (:mod:`fluidplan.io.files`).
    """
    path = Path(path)
    text = read_text(path, error_cls, what, limit=limit)
    if not text.strip():
        raise error_cls(f"{what} is empty", path=path)
    deep = error_cls(f"{what} is nested too deeply (hundreds of levels)", path=path)
    try:
        node = yaml.compose(text, Loader=_Loader)
    except RecursionError:
        raise deep from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or "invalid YAML"
        ctx = exc.context_mark
        if exc.context and ctx is not None and ctx.line + 1 != line:
            # e.g. an unclosed bracket: say where it was opened, too
            problem += f" ({exc.context} on line {ctx.line + 1})"
        raise error_cls(f"YAML syntax error: {problem}", path=path, line=line) from None
    except yaml.reader.ReaderError as exc:     # a character YAML does not allow (NUL, ...)
        line = text.count("\n", 0, exc.position) + 1
        ch = exc.character
        shown = f"U+{ch:04X}" if isinstance(ch, int) else repr(ch)
        raise error_cls(f"YAML error: character {shown} is not allowed in YAML", path=path,
                        line=line) from None
    except yaml.YAMLError as exc:
        raise error_cls(f"YAML error: {_one_line(exc)}", path=path) from None
    if node is None:
        raise error_cls(f"{what} is empty", path=path)
    lines: dict = {}
    _index(node, lines, path, error_cls)
    try:
        data = _Loader(text).construct_document(node)
    except RecursionError:
        raise deep from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise error_cls(f"YAML error: {exc.problem}", path=path,
                        line=mark.line + 1 if mark else None) from None
    except (yaml.YAMLError, ValueError, TypeError) as exc:
        raise error_cls(f"YAML error: {_one_line(exc)}", path=path) from None
    return YamlDoc(data=data, path=path, lines=lines)


def _one_line(exc: BaseException) -> str:
    """An exception's text on one line (PyYAML's span several)."""
    return " ".join(str(exc).split())
