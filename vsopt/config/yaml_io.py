"""YAML in and out: safe, YAML 1.2 scalars, duplicate keys refused, bounded in size and depth."""

from __future__ import annotations

import re
from functools import lru_cache
from itertools import pairwise
from typing import Any

import yaml

from ..errors import ConfigError
from .text import excerpt

#: Limits a person never reaches by accident (a config is 5 levels deep and holds a few hundred
#: values; 2,500 sieve points are about 10,000 values): past them a document is refused with the
#: number before any work that grows with it.
MAX_DEPTH = 32
MAX_VALUES = 100_000


class _Resolver12(yaml.resolver.BaseResolver):
    """The YAML 1.2 core schema's plain scalars (PyYAML resolves YAML 1.1).

    YAML 1.1 reads ``1.8e6`` and ``1e-3`` as strings (its floats need a dot and a signed
    exponent), ``012`` as octal and ``no``/``on`` as booleans; 1.2 reads every number a
    person writes as a number and ``no`` as a string. Digit grouping with ``_`` (1.1) is
    kept. Merge keys (``<<``) are kept as well. No timestamps.
    """


_DIGITS = r"[0-9](?:_?[0-9])*"
_Resolver12.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_Resolver12.add_implicit_resolver(
    "tag:yaml.org,2002:int", re.compile(rf"^(?:[-+]?{_DIGITS}|0o[0-7]+|0x[0-9a-fA-F]+)$"), list("-+0123456789")
)
_Resolver12.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        rf"^(?:[-+]?(?:\.{_DIGITS}|{_DIGITS}(?:\.(?:{_DIGITS})?)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    list("-+0123456789."),
)
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""])
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"^(?:<<)$"), ["<"])

_MERGE_TAG = "tag:yaml.org,2002:merge"


# libyaml's event parser where PyYAML was built with it (about ten times faster than the pure-Python
# scanner, so that the largest file allowed is read in seconds); the composer stays Python's, so that
# nesting is bounded as it is built.
_PARSER = (
    (yaml.cyaml.CParser,)
    if getattr(yaml, "__with_libyaml__", False)
    else (yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser)
)


class _Loader(*_PARSER, yaml.composer.Composer, yaml.constructor.SafeConstructor, _Resolver12):
    """Safe construction, YAML 1.2 scalars, duplicate keys refused, nesting and size bounded while composing."""

    def __init__(self, stream):
        if _PARSER[0] is yaml.reader.Reader:
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)
        else:
            yaml.cyaml.CParser.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _Resolver12.__init__(self)
        self._depth = 0
        self._values = 0

    def compose_node(self, parent, index):
        # The composer recurses per level: bound it here, before Python's recursion limit does,
        # and count the values as they come, before a large document is built.
        self._depth += 1
        self._values += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested more than {MAX_DEPTH} levels deep (the limit)", self.peek_event().start_mark
                )
            if self._values > MAX_VALUES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"the document holds more than {MAX_VALUES:,} values (the limit)",
                    self.peek_event().start_mark,
                )
            return yaml.composer.Composer.compose_node(self, parent, index)
        finally:
            self._depth -= 1

    def single_node(self):
        """The document's root node, composed in Python over the parser's events."""
        return yaml.composer.Composer.get_single_node(self)


class _Dumper(_Resolver12, yaml.SafeDumper):
    """Safe dumping with the loader's resolver, so a string such as '1e6' is quoted and reads back a string
    (the resolver first in the MRO: its implicit resolvers replace SafeDumper's YAML 1.1 ones)."""


def _construct_mapping(loader, node, deep=False):
    """A mapping whose explicit keys are unique (a duplicate is a silent typo otherwise)."""
    seen = {}
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:
            continue  # '<<: *defaults' may be overridden by the keys beside it
        key = loader.construct_object(key_node, deep=deep)
        try:
            first = seen.get(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a mapping key must be a plain value, not a {type(key).__name__}", key_node.start_mark
            ) from None
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {excerpt(key)} (first on line {first + 1})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


def _construct_int(loader, node):
    """YAML 1.2 integers: decimal (a leading 0 is not octal), 0o octal, 0x hex; bounded in length."""
    text = loader.construct_scalar(node).replace("_", "")
    sign, body = (-1, text[1:]) if text[:1] == "-" else (1, text.lstrip("+"))
    if len(body) > 30:
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"an integer of {len(body)} digits (write large numbers with an exponent, e.g. 1.8e6)",
            node.start_mark,
        )
    base = {"0o": 8, "0x": 16}.get(body[:2], 10)
    try:
        return sign * int(body[2:] if base != 10 else body, base)
    except ValueError:
        problem = f"{excerpt(text)} is not an integer"
        raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from None


def _construct_float(loader, node):
    try:
        return yaml.constructor.SafeConstructor.construct_yaml_float(loader, node)
    except ValueError:
        text = loader.construct_scalar(node)
        problem = f"{excerpt(text)} is not a number"
        raise yaml.constructor.ConstructorError(None, None, problem, node.start_mark) from None


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _construct_float)


def _measure(node, depth: int, memo: dict, active: set) -> tuple[int, int]:
    """(values, height) of ``node`` with its aliases expanded, refusing past the limits.

    An alias is a reference, so a few lines can stand for 10^9 values (a "billion laughs"):
    every later step (validation, messages, copies per study case) would expand them. Sizes
    are memoized per node, so the count costs one visit per distinct node, and it stops as
    soon as a limit is passed.
    """
    key = id(node)
    if key in memo:
        size, height = memo[key]
    else:
        if key in active:
            raise yaml.composer.ComposerError(
                None, None, "an alias refers to a value that contains it (a cycle)", node.start_mark
            )
        if depth > MAX_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f"nested more than {MAX_DEPTH} levels deep through aliases (the limit)", node.start_mark
            )
        active.add(key)
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
        else:
            children = ()
        size, height = 1, 0
        for child in children:
            s, h = _measure(child, depth + 1, memo, active)
            size += s
            height = max(height, h + 1)
            if size > MAX_VALUES:
                raise yaml.composer.ComposerError(
                    None,
                    None,
                    f"the document holds more than {MAX_VALUES:,} values (the limit), "
                    "counting each alias (*name) as the values it stands for",
                    node.start_mark,
                )
        active.discard(key)
        memo[key] = (size, height)
    if depth + height > MAX_DEPTH:
        raise yaml.composer.ComposerError(
            None, None, f"nested more than {MAX_DEPTH} levels deep through aliases (the limit)", node.start_mark
        )
    return size, height


def read_yaml(text: str, source: str) -> Any:
    """Parse YAML text (safe, YAML 1.2 scalars, bounded); errors name their line.

    Examples
    --------
    >>> read_yaml("kx: 1.8e6\\nflag: no\\n", "example")
    {'kx': 1800000.0, 'flag': 'no'}
    """
    loader = None
    try:
        loader = _Loader(text)  # PyYAML's own reader checks the characters here already
        node = loader.single_node()
        if node is None:
            return None
        _measure(node, 1, {}, set())
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:
        # libyaml reports the offset in the UTF-8 bytes, PyYAML's reader in characters
        before = text[: exc.position] if _PARSER[0] is yaml.reader.Reader else text.encode()[: exc.position]
        line = before.count("\n" if isinstance(before, str) else b"\n") + 1
        char = f"#x{exc.character:04x}" if isinstance(exc.character, int) else excerpt(exc.character)
        raise ConfigError(
            source, [f"YAML error at line {line}: unacceptable character {char} ({exc.reason}); is it a text file?"]
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or excerpt(str(exc), 200)
        if isinstance(exc, yaml.composer.ComposerError) and exc.context:  # "expected a single document ..."
            problem = f"{exc.context}, {problem}"
        if problem == "exceeded maximum nesting depth":  # libyaml's own limit (1000), met first in flow style
            problem = f"nested more than {MAX_DEPTH} levels deep (the limit)"
        syntax = isinstance(exc, (yaml.scanner.ScannerError, yaml.parser.ParserError))
        kind = "YAML syntax error" if syntax else "YAML error"
        raise ConfigError(source, [f"{kind}{where}: {problem}"]) from None
    finally:
        if loader is not None:
            loader.dispose()


def dump_yaml(data: Any) -> str:
    """YAML text that :func:`read_yaml` reads back as ``data`` (safe types, key order kept)."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True)


class _MarkComposer(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, yaml.composer.Composer, _Resolver12):
    """Nodes with their marks in characters (the Python reader's; libyaml's may count bytes), for editing text."""

    def __init__(self, stream):
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        _Resolver12.__init__(self)


class NotEditable(ValueError):
    """A document whose layout :func:`edit_yaml` does not edit in place (flow style, aliases, merge keys)."""


def _entry(node, key: str):
    """(key node, value node) of ``key`` in a mapping node, or None."""
    if not isinstance(node, yaml.MappingNode):
        raise NotEditable("not a mapping")
    for k, v in node.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return k, v
    return None


def _last_mark(node):
    """The end of the last scalar inside ``node`` (a block collection's own end lies on the next key)."""
    while isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and node.value and not node.flow_style:
        node = node.value[-1][1] if isinstance(node, yaml.MappingNode) else node.value[-1]
    return node.end_mark


def _line_end(text: str, index: int) -> int:
    end = text.find("\n", index)
    return len(text) if end < 0 else end


@lru_cache(maxsize=8)
def _composed(text: str):
    """The node tree of ``text``, marks in characters; cached, as a study edits one base text for every case
    (the tree is only read)."""
    composer = _MarkComposer(text)
    try:
        return composer.get_single_node()
    except yaml.YAMLError as exc:
        raise NotEditable(str(exc)) from None
    finally:
        composer.dispose()


def edit_yaml(
    text: str,
    values: dict[tuple[str, ...], str],
    delete: tuple[tuple[str, ...], ...] = (),
    comments: dict[tuple[str, ...], str] | None = None,
) -> str:
    """``text`` with scalars replaced and entries removed in place, every comment and layout kept.

    Parameters
    ----------
    text
        A YAML document (already read by :func:`read_yaml`, so bounded and valid).
    values
        Key path -> the new value as plain YAML text (``("parameters", "ky"): "19.204 kN/m"``); a path whose
        last key is missing is added to its (block) mapping after the last entry.
    delete
        Key paths whose whole entry (key, value and their lines) is removed.
    comments
        Key path -> the comment that replaces the line's own after the new value (``{old}`` in it: the value
        it replaces, as the text had it; the old comment is quoted after it); for an export, whose old
        comments speak of the old values.

    Raises
    ------
    NotEditable
        Where the document's layout is not edited in place (the caller writes it fresh instead).

    Examples
    --------
    >>> edit_yaml("a: 1  # one\\nb:\\n  c: 2\\n", {("a",): "3 mm"}, delete=(("b",),))
    'a: 3 mm # one\\n'
    """
    root = _composed(text)
    edits = []  # (start, end, replacement), character offsets into text
    for path, new in values.items():
        parent = root
        for key in path[:-1]:
            found = _entry(parent, key)
            if found is None:
                raise NotEditable(f"no {'.'.join(path[:-1])} to write {path[-1]} into")
            parent = found[1]
        found = _entry(parent, path[-1])
        if found is not None:
            node = found[1]
            if not isinstance(node, yaml.ScalarNode):
                raise NotEditable(f"{'.'.join(path)} is not a single value")
            start, end = node.start_mark.index, node.end_mark.index
            gap = len(text[end : _line_end(text, end)]) - len(text[end : _line_end(text, end)].lstrip(" "))
            note = None if parent.flow_style else (comments or {}).get(path)  # a comment ends a flow mapping
            if note is not None:  # the line's comment replaced (or one added), quoting the old one
                rest = text[end : _line_end(text, end)].strip()
                was = rest[1:].strip() if rest.startswith("#") else ""
                note = note.replace("{old}", text[start:end]) + (f"; the source's comment: {was}" if was else "")
                new = new + " " * max(2, gap) + "# " + note
                end = _line_end(text, end)
            elif text[end + gap : end + gap + 1] == "#":  # keep the line's comment in its column (one space at least)
                new = new + " " * max(1, gap - (len(new) - (end - start)))
                end += gap
            edits.append((start, end, new))
        elif isinstance(parent, yaml.MappingNode) and parent.value and not parent.flow_style:
            at = _line_end(text, _last_mark(parent).index)
            edits.append((at, at, "\n" + " " * parent.value[0][0].start_mark.column + f"{path[-1]}: {new}"))
        else:
            raise NotEditable(f"cannot add {'.'.join(path)} to an empty or flow-style mapping")
    for path in delete:
        parent = root
        for key in path[:-1]:
            found = _entry(parent, key)
            parent = found[1] if found is not None else None
            if parent is None:
                break
        found = _entry(parent, path[-1]) if parent is not None else None
        if found is None:
            continue
        key_node, value_node = found
        start = text.rfind("\n", 0, key_node.start_mark.index) + 1
        if text[start : key_node.start_mark.index].strip() or (parent.flow_style):
            raise NotEditable(f"{'.'.join(path)} does not start its own line")
        end = _line_end(text, _last_mark(value_node).index)
        edits.append((start, min(end + 1, len(text)), ""))
    edits.sort()
    if any(a[1] > b[0] for a, b in pairwise(edits)):
        raise NotEditable("overlapping edits")
    out = text
    for start, end, new in reversed(edits):
        out = out[:start] + new + out[end:]
    return out.rstrip("\n") + "\n" if out.strip() else out
