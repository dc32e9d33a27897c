"""Bounded, strict YAML for description files and ``--set`` values.

PyYAML's ``SafeLoader`` builds no arbitrary objects, but it does not bound the work a file
can cause or refuse ambiguity:

* an alias bomb ("billion laughs") is a tiny node graph whose expansion (printing, copying,
  validating) is exponential: aliases are refused while composing, before any value exists;
* deep nesting overflows the recursive composer (a RecursionError traceback): the depth is
  limited, as are the number of nodes and the size of the input;
* a duplicate key silently lets the last one win: it is refused, naming the key and lines;
* binary files, UTF-16/32 and bytes that are not UTF-8 get one line naming the problem;
* YAML 1.1 reads ``1e7`` (an exponent without a dot, or an exponent without its sign) as
  a string, where every user (and YAML 1.2) reads a number: such scalars are floats here.

Every refusal raises :class:`YamlError` (a reason and, where known, the 1-based line);
``jumper_description.design.description`` turns it into a ``DescriptionError`` naming the file.
The values themselves are never echoed in full (``shown`` bounds any repr).
"""
from __future__ import annotations

import codecs
import re
import reprlib
from pathlib import Path
from typing import ClassVar

import yaml
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, ScalarNode

#: the default description is ~5 kB; a long tape-law table stays far below this
MAX_BYTES = 256 * 1024
#: a description is 3 deep (section, key, list); leave room, refuse runaway nesting
MAX_DEPTH = 20
#: scalars, sequences and mappings composed; bounds the time spent on one file
MAX_NODES = 20_000
#: longest key, or key path, a message names in full
MAX_SHOWN = 80

_MERGE_TAG = 'tag:yaml.org,2002:merge'
_BOMS = ((codecs.BOM_UTF32_LE, 'UTF-32'), (codecs.BOM_UTF32_BE, 'UTF-32'),
         (codecs.BOM_UTF16_LE, 'UTF-16'), (codecs.BOM_UTF16_BE, 'UTF-16'))

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = MAX_SHOWN
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxlevel = 2


class YamlError(ValueError):
    """Input that the bounded loader refuses: ``reason`` and the 1-based ``line`` (or None)."""

    def __init__(self, reason: str, line: int | None = None):
        self.reason = reason
        self.line = line
        super().__init__(reason if line is None else f'{reason} (line {line})')


def shown(value) -> str:
    """A repr of ``value`` bounded in length and depth, whatever its size: on one line."""
    return _REPR.repr(value)


def shown_path(path) -> str:
    """A file name as a message shows it: as is when printable, else its ascii() form."""
    text = str(path)
    return text if text.isprintable() else ascii(text)


def shown_key(key) -> str:
    """A key or key path as a message shows it: as is when short and printable, else a
    bounded repr (a key with a newline or 100 kB of text cannot break the one-line error)."""
    text = str(key)
    if len(text) <= MAX_SHOWN and text.isprintable():
        return text
    return shown(text)


def clipped(text, limit: int = 2 * MAX_SHOWN) -> str:
    """``text`` on one line and at most ``limit`` characters (an exception's message)."""
    text = ' '.join(str(text).split())
    text = text if text.isprintable() else ascii(text)
    return text if len(text) <= limit else text[:limit - 3] + '...'


class _Refused(yaml.MarkedYAMLError):
    """Well-formed YAML that a description file may not contain (alias, duplicate, ...)."""

    def __init__(self, problem: str, mark):
        super().__init__(problem=problem, problem_mark=mark)


#: a float with an exponent that YAML 1.1's resolver leaves a string: 1e7, 2.e2, .5e3, -1E-3
_EXPONENT_FLOAT = re.compile(r'^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$')
_FLOAT_TAG = 'tag:yaml.org,2002:float'


class BoundedLoader(yaml.SafeLoader):
    """SafeLoader that refuses aliases, merge keys, duplicate keys and runaway input, and
    reads ``1e7`` as the number it is."""

    # the class's own copy: adding a resolver must not change yaml.SafeLoader for others
    yaml_implicit_resolvers: ClassVar[dict] = {k: list(v)
                               for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent, index):
        if self.check_event(AliasEvent):
            event = self.peek_event()
            raise _Refused('aliases (*name) are not allowed in a description',
                           event.start_mark)
        self._nodes += 1
        if self._nodes > MAX_NODES:
            raise _Refused(f'more than {MAX_NODES} values', self.peek_event().start_mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _Refused(f'nested deeper than {MAX_DEPTH} levels',
                               self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_object(self, node, deep=False):
        try:
            return super().construct_object(node, deep)
        except (ValueError, OverflowError) as exc:   # e.g. a 5000-digit int, 2001-13-45
            raise _Refused(f'cannot read the value: {clipped(exc)}', node.start_mark) \
                from None

    def construct_mapping(self, node, deep=False):
        if isinstance(node, MappingNode):
            self._refuse_duplicates(node)
        return super().construct_mapping(node, deep)

    def _refuse_duplicates(self, node: MappingNode):
        seen: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                raise _Refused('merge keys (<<) are not allowed in a description',
                               key_node.start_mark)
            if not isinstance(key_node, ScalarNode):
                continue          # a list or mapping as a key: SafeLoader refuses it
            key = self.construct_object(key_node)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise _Refused(f'duplicate key {shown_key(key)} (first on line {seen[key]})',
                               key_node.start_mark)
            seen[key] = line


# after the int resolver (resolvers are tried in order): '7' stays an int
BoundedLoader.add_implicit_resolver(_FLOAT_TAG, _EXPONENT_FLOAT, list('-+0123456789.'))


def _check_size(n_bytes: int) -> None:
    if n_bytes > MAX_BYTES:
        raise YamlError(f'larger than {MAX_BYTES // 1024} KiB')


def decode(data: bytes) -> str:
    """UTF-8 text of ``data`` (a UTF-8 BOM is dropped), or YamlError naming the problem."""
    _check_size(len(data))
    for bom, name in _BOMS:
        if data.startswith(bom):
            raise YamlError(f'{name} encoded; description files must be UTF-8')
    nul = data.find(b'\0')
    if nul >= 0:
        raise YamlError(f'binary or UTF-16/32 data (NUL byte at offset {nul}); description '
                        'files must be UTF-8 text')
    try:
        text = data.decode('utf-8-sig')
    except UnicodeDecodeError as exc:
        raise YamlError(f'not UTF-8 text (byte 0x{data[exc.start]:02x} at offset '
                        f'{exc.start})', data.count(b'\n', 0, exc.start) + 1) from None
    return text


def _first_unprintable(text: str):
    """(line, char) of the first character YAML does not allow, or None."""
    match = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if match is None:
        return None
    return text.count('\n', 0, match.start()) + 1, match.group()


def load_text(text: str):
    """The one YAML document in ``text`` (None when empty), bounded and strict."""
    _check_size(len(text.encode('utf-8', 'surrogatepass')))
    bad = _first_unprintable(text)
    if bad is not None:
        line, char = bad
        raise YamlError(f'character U+{ord(char):04X} is not allowed in YAML text', line)
    loader = BoundedLoader(text)
    try:
        return loader.get_single_data()
    except _Refused as exc:
        raise YamlError(exc.problem, exc.problem_mark.line + 1) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = clipped(': '.join(t for t in (exc.context, exc.problem) if t))
        raise YamlError(f'not valid YAML: {problem}',
                        None if mark is None else mark.line + 1) from None
    except yaml.YAMLError as exc:
        raise YamlError(f'not valid YAML: {clipped(exc)}') from None
    finally:
        loader.dispose()


def read_file(path) -> object:
    """The YAML document in the file at ``path``, read at most MAX_BYTES + 1 bytes deep.
    OSError propagates (the caller names the file)."""
    with Path(path).open('rb') as fh:
        data = fh.read(MAX_BYTES + 1)
    return load_text(decode(data))


__all__ = [
    'MAX_BYTES',
    'MAX_DEPTH',
    'MAX_NODES',
    'BoundedLoader',
    'YamlError',
    'clipped',
    'decode',
    'load_text',
    'read_file',
    'shown',
    'shown_key',
    'shown_path',
]
