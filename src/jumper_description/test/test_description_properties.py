"""Property-based tests of every description-level entry point over random partial overlays
(conftest's ``overlays``: values near the default, at and beyond each key's domain, and
everything a user may type): ``load_description`` with ``--set``, ``describe`` (in
process) and the nodes' ``description_file`` (``load_node_description``, without ROS).

Each entry point either gives a description whose figures are all finite or refuses with
the typed error (DescriptionError / ParameterError) on one line naming a key at fault (a
key of the overlay, or the key of a rule that reads one); never another exception, never a
numpy warning (warnings are errors here). The deadline (30 s) catches hangs only. Failing
examples hypothesis found are kept as @example. ``JUMPER_PROPERTY_SCALE=20`` searches 20
times longer.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import warnings
from pathlib import Path

from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from jumper_description.cli import main as describe_main
from jumper_description.design.description import DescriptionError, load_description
from jumper_description.design.rules import RULES
from jumper_description.ros.params import ParameterError, load_node_description

SCALE = int(os.environ.get('JUMPER_PROPERTY_SCALE', '1'))


def bounded(n: int):
    """Settings of a property test: ``n`` examples (times the scale), 30 s an example."""
    return settings(max_examples=n * SCALE, deadline=30000,
                    suppress_health_check=[HealthCheck.too_slow])


def overlay_keys(overlay) -> set:
    return {text.partition('=')[0] for text in overlay}


def keys_at_fault(overlay) -> set:
    """The keys a refusal of ``overlay`` may name: its own, and the key of every rule that
    reads one of them (a rule between keys names one of its keys)."""
    own = overlay_keys(overlay)
    return own | {r.key for r in RULES if own & set(r.reads)}


def assert_names_a_key(text: str, overlay) -> None:
    assert '\n' not in text.strip(), text
    assert any(k in text for k in keys_at_fault(overlay)), (text, overlay)


def numbers(obj, path='desc'):
    """(path, float) of every number a description holds (dataclasses, tuples)."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            if f.name != 'raw':
                yield from numbers(getattr(obj, f.name), f'{path}.{f.name}')
    elif isinstance(obj, (tuple, list)):
        for i, v in enumerate(obj):
            yield from numbers(v, f'{path}[{i}]')
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path, float(obj)


def assert_finite(desc) -> None:
    figures = list(numbers(desc)) + [
        ('straight_leaf_angle', desc.straight_leaf_angle), ('eq15_factor', desc.eq15_factor),
        ('chord(start)', desc.chord(desc.snap.start_angle)), ('chord(0)', desc.chord(0.0))]
    bad = [(p, v) for p, v in figures if not math.isfinite(v)]
    assert not bad, bad
    assert desc.masses.tape_each > 0.0 and desc.leaf.bending_stiffness > 0.0


@contextlib.contextmanager
def strict():
    """Every warning an error: none may reach a user's terminal."""
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        yield


def check_load(overlay) -> None:
    with strict():
        try:
            desc = load_description(overrides=overlay)
        except DescriptionError as exc:
            assert exc.key and exc.reason, exc
            assert_names_a_key(str(exc), overlay)
            event('refused')
            return
    event('accepted')
    assert_finite(desc)


def test_load_description_over_overlays(overlays):
    @bounded(100)
    @example(['environment.gravity_m_s2=0'])
    @example(['actuators.f2_springs_per_half=0'])
    @example(['leaf_spring.bending_stiffness_Nmm2=1e7', 'mass.total_g=1e6'])
    @example(['leaf_spring.length_mm=1e-300'])
    @example(['corner.alpha_deg=.nan'])
    @example(['tape_law.moment_Nmm=[1, 2]'])
    @example(['tape_law.rotation_deg=abc'])
    @given(overlays())
    def run(overlay):
        check_load(overlay)
    run()


def check_describe(overlay, json: bool) -> None:
    argv = [a for text in overlay for a in ('--set', text)] + (['--json'] if json else [])
    out, err = io.StringIO(), io.StringIO()
    with strict(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = describe_main(argv)
    if rc == 2:
        assert err.getvalue().startswith('describe: error: '), err.getvalue()
        assert_names_a_key(err.getvalue(), overlay)
        assert out.getvalue() == ''
        return
    assert rc == 0 and err.getvalue() == '', (rc, err.getvalue())
    words = out.getvalue().lower().replace(',', ' ').split()
    assert not {'nan', 'inf', '-inf', 'infinity', '-infinity'} & set(words), out.getvalue()


def test_describe_over_overlays(overlays):
    @bounded(40)
    @example(['environment.gravity_m_s2=0'], False)
    @example(['mass.total_g=1e6'], True)
    @given(overlays(), st.booleans())
    def run(overlay, json):
        check_describe(overlay, json)
    run()


def yaml_file(overlay, folder: Path) -> Path:
    """The overlay as a partial description file (what a node's description_file names)."""
    sections: dict = {}
    lines = []
    for text in overlay:
        key, _, value = text.partition('=')
        section, _, name = key.partition('.')
        if name:
            sections.setdefault(section, []).append(f'  {name}: {value}')
        else:                                   # a top-level key (name, schema_version)
            lines.append(f'{key}: {value}')
    for section, items in sections.items():
        lines += [f'{section}:'] + items
    path = folder / 'design.yaml'
    path.write_text('\n'.join(lines) + '\n')
    return path


def check_node(overlay, folder: Path) -> None:
    path = yaml_file(overlay, folder)
    with strict():
        try:
            desc = load_node_description(str(path))
        except ParameterError as exc:
            text = str(exc)
            assert text.startswith('description_file '), text
            assert_names_a_key(text, overlay)
            return
    assert_finite(desc)


def test_node_description_file_over_overlays(overlays, tmp_path):
    folder = tmp_path

    @bounded(60)
    @example(['environment.gravity_m_s2=0'])
    @example(['actuators.f2_springs_per_half=0'])
    @example(['environment.gravity_m_s2=1e-300'])
    @given(overlays())
    def run(overlay):
        check_node(overlay, folder)
    run()
