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
