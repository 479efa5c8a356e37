"""The YAML loader and text reader every config goes through, with their safety limits.

``yaml.safe_load`` plus: ``1e-8`` (no dot) is a float, a duplicate key is refused, and so are
nesting deeper than ``MAX_NESTING``, alias expansion past ``MAX_NODES`` (billion laughs) and any
document or file larger than ``MAX_DOCUMENT_BYTES``. Every refusal is a :class:`YamlRefused`
(from :func:`parse_yaml`) or a :class:`~undulate.errors.ConfigError` (from the file readers).
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from undulate.config.limits import MAX_DOCUMENT_BYTES, MAX_NESTING, MAX_NODES
from undulate.errors import ConfigError, UndulateError


class YamlRefused(yaml.YAMLError):
    """A YAML document refused by a safety limit or a duplicate key (``problem`` says which)."""

    def __init__(self, problem: str, mark: Any = None) -> None:
        super().__init__(problem)
        self.problem = problem
        self.problem_mark = mark


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-8`` (no dot) as a float, as users expect, and refuses
    duplicate keys, nesting deeper than ``MAX_NESTING`` and alias expansion past ``MAX_NODES``
    (a billion-laughs document is refused from its node graph, before anything is expanded)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        # the composer recurses once per level: refuse before Python's recursion limit does
        self._depth += 1
        try:
            if self._depth > MAX_NESTING:
                raise YamlRefused(
                    f"nested deeper than {MAX_NESTING} levels", self.peek_event().start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_document(self, node: Any) -> Any:
        _check_expansion(node)
        return super().construct_document(node)

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            first_line: dict[Any, int] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<: *base' then explicit keys: explicit keys override, by design
                key = self.construct_object(key_node, deep=True)
                try:
                    seen = first_line.get(key)
                except TypeError:
                    continue  # an unhashable key: SafeConstructor reports it
                line = key_node.start_mark.line + 1
                if seen is not None:
                    raise YamlRefused(
                        f"duplicate key {short_repr(key)} at lines {seen} and {line} "
                        "(give each key once)",
                        key_node.start_mark,
                    )
                first_line[key] = line
        return super().construct_mapping(node, deep=deep)


def _check_expansion(root: Any) -> None:
    """Refuse a node graph that expands to more than ``MAX_NODES`` values or ``MAX_NESTING``
    levels, or that refers to itself; iterative, memoised per node, so aliases cost nothing."""
    done: dict[int, tuple[int, int]] = {}  # id(node) -> (expanded values, expanded depth)
    pending: set[int] = set()  # nodes on the current path (their children are being visited)
    stack: list[tuple[Any, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        children = _child_nodes(node)
        if children_done:
            sizes = [done[id(c)] for c in children]
            values = 1 + sum(v for v, _ in sizes)
            depth = 1 + max((d for _, d in sizes), default=0)
            if values > MAX_NODES:
                raise YamlRefused(
                    f"the document expands to more than {MAX_NODES} values "
                    "(through aliases '*'); write it out or make it smaller",
                    node.start_mark,
                )
            if depth > MAX_NESTING:
                raise YamlRefused(
                    f"nested deeper than {MAX_NESTING} levels (through aliases '*')",
                    node.start_mark,
                )
            pending.discard(id(node))
            done[id(node)] = (values, depth)
        elif id(node) in pending:
            raise YamlRefused(
                "an anchor refers to itself (self-referencing '&' and '*')", node.start_mark
            )
        elif id(node) not in done:
            pending.add(id(node))
            stack.append((node, True))
            stack.extend((c, False) for c in children)


def _child_nodes(node: Any) -> list[Any]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str) -> Any:
    """``yaml.safe_load`` with the float fix and the limits of :class:`_Loader`.

    Raises ``yaml.YAMLError`` (a :class:`YamlRefused` for a limit or a duplicate key).
    """
    if len(text) > MAX_DOCUMENT_BYTES:
        raise YamlRefused(f"longer than {MAX_DOCUMENT_BYTES} characters")
    return yaml.load(text, Loader=_Loader)


def decode_text(
    data: bytes, path: Path, error: type[UndulateError], expected: str = "a text file"
) -> str:
    """The UTF-8 text of a file's bytes (a BOM is dropped); UTF-16, binary content and bytes
    that are not UTF-8 are one ``error`` naming the file and the offset."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise error(f"{path}: the file is UTF-16; save it as UTF-8")
    if b"\x00" in data:
        raise error(f"{path}: binary content (NUL bytes); expected {expected}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "save it as UTF-8"
        ) from None


def read_bytes(
    path: Path,
    what: str = "config file",
    *,
    max_bytes: int = MAX_DOCUMENT_BYTES,
    error: type[UndulateError] = ConfigError,
) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``; anything else is one ``error``.

    Every file a user names is read through here: a FIFO, a device (``/dev/zero``) or a folder
    is refused before a byte is read (opening a FIFO does not wait for a writer), and the read
    stops one byte past the cap, so no file can hang a command or fill its memory.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise error(f"{path}: not a regular file; the {what} must be a file")
        try:
            data = fh.read(max_bytes + 1)
        except OSError as exc:
            raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise error(f"{path}: larger than {max_bytes} bytes; is it a {what}?")
    return data


def read_text(
    path: Path,
    what: str = "config file",
    *,
    max_bytes: int = MAX_DOCUMENT_BYTES,
    error: type[UndulateError] = ConfigError,
) -> str:
    """A UTF-8 regular text file of at most ``max_bytes`` (:func:`read_bytes`); anything else
    is one ``error``."""
    data = read_bytes(path, what, max_bytes=max_bytes, error=error)
    return decode_text(data, path, error, f"a {what} (text)")


def read_yaml(path: Path) -> dict[str, Any]:
    """Read one YAML mapping; a missing file or broken YAML raises :class:`ConfigError`."""
    text = read_text(path)
    try:
        doc = parse_yaml(text)
    except YamlRefused as exc:
        mark = exc.problem_mark
        where = f" line {mark.line + 1}:" if mark and "line" not in exc.problem else ""
        raise ConfigError(f"{path}:{where} {exc.problem}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: broken YAML{where}: {problem}") from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(
            f"{path}: the top level must be a mapping of fields, got {type(doc).__name__}"
        )
    return plain_data(doc, str(path))


def plain_data(value: Any, where: str) -> Any:
    """Plain JSON-like data: dates become strings; self-referencing anchors are refused."""
    try:
        return json.loads(json.dumps(value, default=str))
    except (ValueError, RecursionError):
        raise ConfigError(f"{where}: self-referencing YAML anchors are not supported") from None


def short_repr(value: Any) -> str:
    """A value as an error message shows it: its repr, cut to 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def finite_number(text: str, non_finite: str) -> float:
    """A data file's cell ``text`` as a finite float; else a ValueError saying why, for the
    reader to prefix with the file, line and column: ``'abc' is not a number`` (the text cut
    to 30 characters), or ``non_finite`` with the text's repr for its ``{}``."""
    try:
        value = float(text)
    except ValueError:
        shown = text if len(text) <= 30 else text[:27] + "..."
        raise ValueError(f"{shown!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(non_finite.format(repr(text)))
    return value
