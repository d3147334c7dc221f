"""Costs bounded before work: exclusion in linear time, a design's size, the
manipulations' dots and samples, fit's arrays, recordings as untrusted input,
terak-replay's output and internal errors turned into messages.

No timing is asserted here: bench/hostile.py measures the same cases (each
under 2 s and 300 MB) and tests/test_hostile.py runs them with a timeout.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pointlight_dsl.design.model import load_design
from pointlight_dsl.diagnostics import SpecError

ROOT = Path(__file__).resolve().parent.parent
CIRCLE = ROOT / "library" / "shum-1981" / "circle.toml"


def write_design(folder: Path, text: str) -> Path:
    (folder / "base.toml").write_bytes(CIRCLE.read_bytes())
    path = folder / "d.toml"
    path.write_text('pointlight_design = 1\nbase = "base.toml"\n' + text)
    return path


# --------------------------------------------------------------------------
# [[exclude]] by masks gives what the definition says


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 4), min_size=1, max_size=3), st.data())
def test_exclusion_by_masks_is_the_definition(tmp_path_factory, sizes, data):
    keys = ["cycles", "samples_per_cycle", "cx"][: len(sizes)]
    paths = {"cx": "/dot/0/center/0"}
    text = 'name = "c-{index}"\n'
    for k, n in zip(keys, sizes):
        text += f'[[factor]]\nname = "{k}"\npath = "{paths.get(k, "/display/" + k)}"\nlevels = {json.dumps([10 * (j + 1) for j in range(n)])}\n'
    # Rules over any subset of the factors, each naming one level or a list.
    rules = data.draw(
        st.lists(
            st.dictionaries(st.sampled_from(range(len(sizes))), st.sets(st.integers(0, 3), min_size=1, max_size=2), min_size=1),
            max_size=4,
        )
    )
    rules = [{k: {j for j in picks if j < sizes[k]} for k, picks in r.items()} for r in rules]
    rules = [r for r in rules if all(r.values())]
    for r in rules:
        text += "[[exclude]]\n" + "".join(f"{keys[k]} = {json.dumps([str(10 * (j + 1)) for j in sorted(p)])}\n" for k, p in r.items())
    full = list(itertools.product(*[range(n) for n in sizes]))
    kept = [c for c in full if not any(all(c[k] in p for k, p in r.items()) for r in rules)]
    path = write_design(tmp_path_factory.mktemp("excl"), text)
    if not kept:
        with pytest.raises(SpecError, match="the exclusions leave none"):
            load_design(path, compile_check=False)
        return
    assert [c.levels for c in load_design(path, compile_check=False).conditions] == kept


def test_exclusion_by_value_and_by_label(tmp_path):
    text = (
        'name = "c-{a}-{b}"\n[[factor]]\nname = "a"\npath = "/display/cycles"\nlevels = [1, 2, 3]\n'
        '[[factor]]\nname = "b"\npath = "/dot/0/center/0"\nlevels = [10, 20]\nlabels = ["x", "y"]\n'
        "[[exclude]]\na = 2\n[[exclude]]\na = \"3\"\nb = \"y\"\n"
    )
    d = load_design(write_design(tmp_path, text), compile_check=False)
    assert [c.levels for c in d.conditions] == [(0, 0), (0, 1), (2, 0)]


def test_many_bad_exclude_rules_are_reported_briefly(tmp_path):
    text = 'name = "c-{a}"\n[[factor]]\nname = "a"\npath = "/display/cycles"\nlevels = [1, 2]\n'
    text = "exclude = [" + ",".join(f'{{a = "{i + 5}"}}' for i in range(500)) + "]\n" + text
    with pytest.raises(SpecError) as e:
        load_design(write_design(tmp_path, text), compile_check=False)
    lines = str(e.value).splitlines()
    assert len(lines) == 21 and "... and 480 more problems in [[exclude]]" in lines[-1]


# --------------------------------------------------------------------------
# Manipulations counted before they are applied; no line over 1,000 characters


def _walker(manipulations: list[str], samples_per_cycle: int = 100) -> str:
    calls = ", ".join(json.dumps(m) for m in manipulations)
    return f'pointlight = 1\n[display]\nname = "m"\nsamples_per_cycle = {samples_per_cycle}\ncycles = 1\n[[figure]]\nname = "w"\nmodel = "walker()"\nmanipulations = [{calls}]\n'


def _compile_text(tmp_path: Path, text: str):
    from pointlight_dsl.compiler.document import compile_file

    path = tmp_path / "s.toml"
    path.write_text(text)
    return compile_file(path)


def test_lifetime_of_a_million_lives_is_refused_before_it_is_made(tmp_path):
    with pytest.raises(SpecError) as e:
        _compile_text(tmp_path, _walker(["lifetime(frames=1, dots=10000, seed=1)"]))
    (d,) = e.value.diagnostics
    assert d.pointer == "/figure/0/manipulations/0"
    assert "lifetime(frames=1, dots=10000) on figure 'w' makes up to 1,020,000 dots, over the compiled dots cap of 50,000" in d.message


def test_stacked_masks_are_counted_together_before_any_is_applied(tmp_path):
    with pytest.raises(SpecError) as e:
        _compile_text(tmp_path, _walker(["mask(dots=10000, seed=1)"] * 100))
    (d,) = e.value.diagnostics
    assert d.pointer == "/figure/0/manipulations/4" and "makes up to 50,013 dots" in d.message


def test_masks_over_figures_count_the_dots_made_before(tmp_path):
    fig = '[[figure]]\nname = "w{i}"\nmodel = "walker()"\nmanipulations = ["mask(dots=9000, seed=1)"]\n'
    text = 'pointlight = 1\n[display]\nname = "m"\nsamples_per_cycle = 10\ncycles = 1\n' + "".join(fig.format(i=i) for i in range(6))
    with pytest.raises(SpecError) as e:
        _compile_text(tmp_path, text)
    assert e.value.diagnostics[0].pointer == "/figure/5/manipulations/0"


def test_mask_samples_are_counted_against_max_samples(tmp_path):
    from pointlight_dsl.compiler.document import compile_document
    import tomllib

    doc = tomllib.loads(_walker(["mask(dots=1000, seed=1)"], samples_per_cycle=1000))
    with pytest.raises(SpecError, match="makes up to 1,014,013 visible samples over 1,001 frames, over the limit of 100,000"):
        compile_document(doc, "s.toml", max_samples=100_000)


def test_a_manipulation_within_the_caps_still_compiles(tmp_path):
    c = _compile_text(tmp_path, _walker(["lifetime(frames=6, dots=5, seed=1)", "mask(dots=20, seed=1)"], samples_per_cycle=30))
    assert len(c.display.dots) > 20


def test_no_diagnostic_line_is_over_1000_characters():
    from pointlight_dsl.diagnostics import Diagnostic

    text = str(Diagnostic("x" * 5000 + "END", file="f.toml", pointer="/dot/0", hint="a hint"))
    assert len(text) == 1000 and text.startswith("f.toml:/dot/0: error: xxx") and text.endswith("END; a hint")
    assert "characters cut" in text
