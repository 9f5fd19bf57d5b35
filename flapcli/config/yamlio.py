"""Safe YAML with line numbers: plain data only, bounded size, depth and alias expansion."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

MAX_FILE_BYTES = 1_000_000  # a config is a few kB; anything larger is refused unread
MAX_EXPANDED_NODES = 200_000  # alias expansion budget ("billion laughs" fails fast)
MAX_DEPTH = 40  # nesting depth of mappings and lists
_EXP_FLOAT = re.compile(r"^[-+]?(?:\d+\.?\d*|\.\d+)[eE][-+]?\d+$")
ALLOWED_TAGS = {"tag:yaml.org,2002:" + t for t in ("str", "int", "float", "bool", "null", "map", "seq")}


@dataclass(frozen=True)
class Problem:
    """One problem in one file: ``file:line: key.path: message``."""

    file: str
    path: str
    message: str
    line: int | None = None

    def __str__(self) -> str:
        loc = f"{self.file}:{self.line}" if self.line else self.file
        key = f" {self.path}:" if self.path else ""
        return f"{loc}:{key} {self.message}"


class ConfigError(Exception):
    """Raised with every problem found in one or more files (exit status 2)."""

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


MAX_KEY_SHOWN = 60  # a longer key is cut short in messages


def _key_text(key) -> str:
    """A key as a message shows it: cut short when long, invisible characters escaped (a BOM or a
    zero-width space in a key would otherwise print as the key it spoils)."""
    key = str(key)
    if len(key) > MAX_KEY_SHOWN:
        key = f"{key[:40]}...({len(key)} characters)"
    if not key.isprintable():
        key = "".join(c if c.isprintable() else ascii(c)[1:-1] for c in key)
    return key


def path_str(path: tuple) -> str:
    """``("wing", "chord")`` -> ``wing.chord``; ``("waypoints", 2, "time")`` -> ``waypoints[2].time``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{_key_text(p)}" if out else _key_text(p))
    return out


@dataclass
class Document:
    """A parsed YAML document: plain data plus the line of every key path."""

    file: str
    data: Any
    lines: dict = field(default_factory=dict)
    path: Path | None = None


def _fail(file: str, path: tuple, message: str, node) -> ConfigError:
    return ConfigError([Problem(file, path_str(path), message, node.start_mark.line + 1)])


def _convert(node, loader, path, lines, budget, file, depth=0, above=()) -> Any:
    budget[0] += 1
    if budget[0] > MAX_EXPANDED_NODES:
        raise _fail(file, (), f"document expands to more than {MAX_EXPANDED_NODES} nodes (alias bomb?)", node)
    if any(node is a for a in above):
        raise _fail(file, path, "recursive alias (an anchor used inside itself)", node)
    above = (*above, node)
    if depth > MAX_DEPTH:
        raise _fail(file, path, f"nested more than {MAX_DEPTH} levels deep", node)
    lines.setdefault(path, node.start_mark.line + 1)
    if node.tag not in ALLOWED_TAGS:
        raise _fail(file, path, f"YAML tag {node.tag!r} is not allowed (plain data only)", node)
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise _fail(file, path, "mapping keys must be plain scalars", key_node)
            if key_node.tag == "tag:yaml.org,2002:merge":  # before the tag check, which refuses it too
                raise _fail(file, path, "merge keys '<<' are not supported", key_node)
            if key_node.tag not in ALLOWED_TAGS:
                raise _fail(
                    file, path, f"YAML tag {key_node.tag!r} is not allowed (plain data only)", key_node
                )
            key = _construct(key_node, loader, path, file)
            key = str(key)
            if key in out:
                raise _fail(file, path + (key,), "duplicate key", key_node)
            lines[path + (key,)] = key_node.start_mark.line + 1
            out[key] = _convert(value_node, loader, path + (key,), lines, budget, file, depth + 1, above)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [
            _convert(n, loader, path + (i,), lines, budget, file, depth + 1, above)
            for i, n in enumerate(node.value)
        ]
    if node.tag == "tag:yaml.org,2002:str" and node.style is None and _EXP_FLOAT.match(node.value):
        return float(node.value)  # YAML 1.1 reads 1e-3 as text; YAML 1.2 and every user read a number
    return _construct(node, loader, path, file)


def _construct(node, loader, path, file) -> Any:
    """A scalar (value or key) as Python data, or a problem naming what could not be read."""
    try:
        return loader.construct_object(node)
    except (yaml.YAMLError, ValueError, OverflowError, KeyError, TypeError):  # KeyError: !!bool maybe
        shown = repr(node.value) if len(str(node.value)) <= 40 else "the value"
        tag = node.tag.rsplit(":", 1)[-1]
        raise _fail(file, path, f"cannot read {shown} as a YAML {tag}", node) from None


def load_yaml(path: str | os.PathLike) -> Document:
    """Read a YAML file safely: plain data, no tags, no duplicate or merge keys, bounded size,
    depth and alias expansion.

    Raises
    ------
    ConfigError
        With one problem naming the file (and line) when the file cannot be used.
    """
    p = Path(path)
    file = str(path)
    try:
        if not p.exists():
            raise ConfigError([Problem(file, "", "file not found")])
        if not p.is_file():
            raise ConfigError([Problem(file, "", "not a regular file")])
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(
                [Problem(file, "", f"file is {size} bytes; configs are limited to {MAX_FILE_BYTES} bytes")]
            )
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError([Problem(file, "", f"cannot read the file ({exc.strerror or exc})")]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([Problem(file, "", f"not UTF-8 text ({exc.reason})")]) from None
    if not text.strip():
        raise ConfigError([Problem(file, "", "file is empty")])
    return parse_yaml_text(text, file, p)


def parse_yaml_text(text: str, file: str = "<string>", path: Path | None = None) -> Document:
    """Parse YAML text with the same rules as :func:`load_yaml`."""
    loader = None
    try:
        loader = yaml.SafeLoader(text)  # checks every character: a control character fails here
        node = loader.get_single_node()
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        msg = f"invalid YAML: character #x{code:04x} is not allowed (a control character)"
        raise ConfigError([Problem(file, "", msg, line)]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        msg = f"invalid YAML: {exc.problem}" + (f" ({exc.context})" if exc.context else "")
        raise ConfigError([Problem(file, "", msg, mark.line + 1 if mark else None)]) from None
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ConfigError([Problem(file, "", f"invalid YAML: {first}")]) from None
    except RecursionError:
        raise ConfigError(
            [Problem(file, "", f"invalid YAML: nested more than {MAX_DEPTH} levels deep")]
        ) from None
    finally:
        if loader is not None:
            loader.dispose()
    if node is None:
        raise ConfigError([Problem(file, "", "file holds no YAML document")])
    lines: dict = {}
    data = _convert(node, yaml.SafeLoader(""), (), lines, [0], file)
    return Document(file=file, data=data, lines=lines, path=path)
