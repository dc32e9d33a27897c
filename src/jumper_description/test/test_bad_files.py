"""A table of bad description files and --set values: each is refused with a DescriptionError
whose one-line message names the file (or key) and a recognisable reason; the describe CLI
prints that one line and exits 2, never a traceback."""
from __future__ import annotations

import codecs
import os
import subprocess
import sys

import pytest

from jumper_description import DescriptionError, load_description
from jumper_description.design import yaml_safe

GOOD = 'corner:\n  alpha_deg: 50\n'
#: longest message any refusal may print (the values are never echoed in full)
MAX_MESSAGE = 400


def _bomb(levels: int = 30) -> str:
    """Billion laughs under a known key: 2**levels leaves from a few hundred bytes."""
    lines = ['corner:', '  foot_length_L2_mm: &a0 [1, 1]']
    lines += [f'  x{i}: &a{i} [*a{i - 1}, *a{i - 1}]' for i in range(1, levels)]
    lines.append(f'  alpha_deg: *a{levels - 1}')
    return '\n'.join(lines) + '\n'


def _deep_flow(n=5000, open_='[', close=']'):
    return 'corner:\n  alpha_deg: ' + open_ * n + close * n + '\n'


# (id, file content as str (UTF-8) or bytes, regex the message must contain)
BAD_FILES = [
    ('alias-bomb', _bomb(), r'aliases \(\*name\) are not allowed .*\(line 3\)'),
    ('alias-scalar', 'corner:\n  alpha_deg: &x 50\n  foot_length_L2_mm: *x\n', r'aliases'),
    ('alias-in-list', 'tape_law:\n  rotation_deg: &r [0, 1]\n  moment_Nmm: [*r, 1]\n',
     r'aliases'),
    ('merge-key', 'corner:\n  <<: {alpha_deg: 50}\n', r'merge keys \(<<\) are not allowed'),
    ('duplicate-key', 'corner:\n  alpha_deg: 50\n  alpha_deg: 60\n',
     r'duplicate key alpha_deg \(first on line 2\) \(line 3\)'),
    ('duplicate-section', 'corner:\n  alpha_deg: 50\ncorner:\n  alpha_deg: 60\n',
     r'duplicate key corner \(first on line 1\) \(line 3\)'),
    ('duplicate-flow', 'corner: {alpha_deg: 50, alpha_deg: 51}\n', r'duplicate key alpha_deg'),
    ('duplicate-same-value-other-spelling', 'schema_version: 1\n0x1: a\n1: b\n',
     r'duplicate key 1 \(first on line 2\) \(line 3\)'),
    ('deep-flow-seq-5000', _deep_flow(), r'nested deeper than 20 levels'),
    ('deep-flow-map-5000', 'corner:\n  alpha_deg: ' + '{a: ' * 5000 + '1' + '}' * 5000 + '\n',
     r'nested deeper than 20 levels'),
    ('deep-block-seq-5000', 'corner:\n  alpha_deg:\n  ' + '- ' * 5000 + '1\n',
     r'nested deeper than 20 levels'),
    ('too-many-values', 'tape_law:\n  moment_Nmm: [' + '0,' * 30000 + '0]\n',
     r'more than 20000 values'),
    ('too-large', '#' + 'x' * yaml_safe.MAX_BYTES + '\n', r'larger than 256 KiB'),
    ('utf16-le-bom', GOOD.encode('utf-16'), r'UTF-16 encoded; description files must be UTF-8'),
    ('utf16-be-bom', codecs.BOM_UTF16_BE + GOOD.encode('utf-16-be'), r'UTF-16 encoded'),
    ('utf32-bom', GOOD.encode('utf-32'), r'UTF-32 encoded'),
    ('utf16-no-bom', GOOD.encode('utf-16-le'), r'NUL byte at offset 1'),
    ('binary', bytes(range(256)), r'binary or UTF-16/32 data \(NUL byte at offset 0\)'),
    ('latin1', 'name: caf\xe9\n'.encode('latin-1'),
     r'not UTF-8 text \(byte 0xe9 at offset 9\) \(line 1\)'),
    ('latin1-line-3', ('# x\n' + GOOD + 'name: \xfc\n').encode('latin-1'),
     r'not UTF-8 text \(byte 0xfc .*\(line 4\)'),
    ('truncated-utf8', b'name: \xe2\x82\n', r'not UTF-8 text \(byte 0xe2'),
    ('utf8-surrogate', b'name: \xed\xa0\x80\n', r'not UTF-8 text \(byte 0xed'),
    ('control-bel', 'name: a\x07b\n', r'character U\+0007 is not allowed .*\(line 1\)'),
    ('control-esc', GOOD + 'name: \x1b[31m\n', r'character U\+001B .*\(line 3\)'),
    ('control-del', 'name: a\x7f\n', r'character U\+007F'),
    ('tab-indent', 'corner:\n\talpha_deg: 50\n', r'not valid YAML: .*\(line 2\)'),
    ('unclosed-flow', 'corner: [1, 2\n',
     r'not valid YAML: while parsing a flow sequence: expected'),
    ('unclosed-quote', 'name: "abc\n',
     r'not valid YAML: while scanning a quoted scalar: found unexpected end'),
    ('two-documents', 'name: a\n---\nname: b\n', r'not valid YAML: expected a single document'),
    ('top-level-list', '- 1\n- 2\n', r'top level must be a mapping of sections'),
    ('top-level-scalar', 'just text\n', r'top level must be a mapping of sections'),
    ('int-5000-digits', 'corner:\n  alpha_deg: ' + '9' * 5000 + '\n',
     r'cannot read the value: Exceeds the limit .*\(line 2\)'),
    ('bad-date', 'name: 2001-13-45\n', r'cannot read the value: month must be in 1\.\.12'),
    ('bad-float-tag', 'corner:\n  alpha_deg: !!float abc\n', r'cannot read the value'),
    ('python-tag', 'name: !!python/object/apply:os.system ["true"]\n',
     r'not valid YAML: could not determine a constructor'),
    ('local-tag', 'corner:\n  alpha_deg: !deg 50\n', r'not valid YAML: could not determine'),
    ('bad-base64', 'name: !!binary "a"\n', r'not valid YAML: failed to decode base64'),
    ('binary-value', 'corner:\n  alpha_deg: !!binary aGVsbG8=\n',
     r"corner\.alpha_deg: must be a number, got bytes b'hello'"),
    ('list-as-key', '? [1, 2]\n: 3\n',
     r'not valid YAML: while constructing a mapping: found unhashable key'),
    ('key-with-newline', '"corner\\nx": 1\n', r"'corner\\nx': unknown key"),
    ('huge-string-value', 'corner:\n  alpha_deg: ' + 'x' * 100_000 + '\n',
     r"corner\.alpha_deg: must be a number, got str 'xxx.*\.\.\..*x'$"),
    ('huge-key', '? ' + 'k' * 100_000 + '\n: 1\n', r"^'kkk.*\.\.\..*k': unknown key"),
    ('implicit-key-over-1024', 'k' * 2000 + ': 1\n',
     r'not valid YAML: mapping values are not allowed here \(line 1\)'),
    ('nested-instead-of-number', 'corner:\n  alpha_deg: {a: {b: {c: [1, 2, 3, 4, 5, 6, 7, 8]}}}\n',
     r'corner\.alpha_deg: must be a number, got dict'),
    ('infinite', 'corner:\n  alpha_deg: .inf\n', r'corner\.alpha_deg: must be finite'),
    ('unknown-section', 'cornr:\n  alpha_deg: 50\n', r'cornr: unknown key'),
]


def _write(tmp_path, ident: str, content) -> str:
    path = tmp_path / f'{ident}.yaml'
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding='utf-8')
    return str(path)


def test_table_is_large_and_distinct():
    assert len(BAD_FILES) >= 30
    assert len({row[0] for row in BAD_FILES}) == len(BAD_FILES)
    assert len({row[1] for row in BAD_FILES}) == len(BAD_FILES)


@pytest.mark.parametrize('ident,content,reason', BAD_FILES, ids=[r[0] for r in BAD_FILES])
def test_bad_file_is_refused_in_one_line(tmp_path, ident, content, reason):
    path = _write(tmp_path, ident, content)
    with pytest.raises(DescriptionError, match=reason) as info:
        load_description(path)
    text = str(info.value)
    assert '\n' not in text and '\r' not in text
    assert len(text) <= MAX_MESSAGE + len(path)
    if not info.value.key:                 # file-level problems name the file
        assert text.startswith(path + ': ')


def test_the_good_file_of_the_table_loads(tmp_path):
    """The UTF-16/binary rows encode GOOD: as UTF-8 it is a valid partial description."""
    d = load_description(_write(tmp_path, 'good', GOOD))
    assert d.corner.alpha == pytest.approx(50 * 3.141592653589793 / 180)
    bom = load_description(_write(tmp_path, 'bom', codecs.BOM_UTF8 + GOOD.encode()))
    assert bom.raw == d.raw


def test_limits_leave_room_for_real_files(tmp_path):
    """A tape law of 2000 points (4000 values) under 100 kB of comments loads."""
    tail = [5.1 + (45.0 - 5.1) * i / 1995 for i in range(1996)]
    rot = [0.0, 2.75, 2.85, 5.075] + tail
    mom = [0.0, 650.0, 50.0, 50.0] + [50.0] * len(tail)
    text = (('# ' + 'c' * 1000 + '\n') * 100 + 'tape_law:\n'
            f'  rotation_deg: [{", ".join(f"{r:.6f}" for r in rot)}]\n'
            f'  moment_Nmm: [{", ".join(f"{m:g}" for m in mom)}]\n')
    assert len(text.encode()) < yaml_safe.MAX_BYTES
    d = load_description(_write(tmp_path, 'long', text))
    assert len(d.tape_law.rotation) == 2000


def test_directory_is_refused(tmp_path):
    with pytest.raises(DescriptionError, match='cannot read description file'):
        load_description(tmp_path)


BAD_OVERRIDES = [
    (['corner.alpha_deg=[&a [1, 1], [*a, *a]]'], r'^corner\.alpha_deg: value .*aliases'),
    (['corner.alpha_deg={a: 1, a: 2}'], r'duplicate key a'),
    (['corner.alpha_deg=' + '[' * 5000 + ']' * 5000], r"value '\[\[\[.*nested deeper"),
    (['corner.alpha_deg=a\x07'], r'character U\+0007'),
    (['corner.alpha_deg=' + 'x' * 100_000], r"must be a number, got str 'xx.*\.\.\..*'$"),
    (['corner.alpha_deg=' + '9' * 5000], r'cannot read the value'),
    (['corner.nope=1'], r'^corner\.nope: unknown key'),
    (['corner.alpha_deg=95'], r'^corner\.alpha_deg: must be < 90'),
    (['beam_model.leaf_elements=2.5'], r'must be an integer'),
    (['.'.join(['corner'] * 5000) + '=1'],
     r"^'corner\.corner.*': 5000 parts: description keys have at most 2"),
    (['name=\udcff'], r'character U\+DCFF'),            # a non-UTF-8 byte from argv
]


@pytest.mark.parametrize('overrides,reason', BAD_OVERRIDES,
                         ids=[f'override-{i}' for i in range(len(BAD_OVERRIDES))])
def test_bad_override_is_refused_in_one_line(overrides, reason):
    with pytest.raises(DescriptionError, match=reason) as info:
        load_description(overrides=overrides)
    assert '\n' not in str(info.value) and len(str(info.value)) <= MAX_MESSAGE


CLI_ROWS = ['alias-bomb', 'deep-flow-seq-5000', 'binary', 'utf16-le-bom', 'duplicate-key',
            'int-5000-digits', 'latin1']


@pytest.mark.parametrize('ident', CLI_ROWS)
def test_describe_bad_file_exits_2_with_one_line(tmp_path, ident):
    content, _reason = {r[0]: r[1:] for r in BAD_FILES}[ident]
    path = _write(tmp_path, ident, content)
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, '-m', 'jumper_description.cli', path],
                          check=False, capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 2
    assert proc.stdout == ''
    assert proc.stderr.count('\n') == 1 and proc.stderr.startswith('describe: error: ')
    assert 'Traceback' not in proc.stderr and path in proc.stderr
