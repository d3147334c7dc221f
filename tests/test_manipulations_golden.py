"""Recorded IR of one seed of each random manipulation (tests/golden/manipulations).

The numbers come from the counter-based hash of docs/manipulations.md; any
change to it, to the order of draws or to how a draw is used changes these
files.  Regenerate with PLDC_REGEN_GOLDEN=1 only for a deliberate change,
and say so: every seeded display in every lab changes with it.
"""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

from pointlight_dsl import ir, manipulations
from pointlight_dsl.compiler import manipulate
from pointlight_dsl.compiler.document import compile_file

GOLDEN = Path(__file__).parent / "golden" / "manipulations"
REGEN = bool(os.environ.get("PLDC_REGEN_GOLDEN"))


def check(name: str, display: ir.Display) -> None:
    text = json.dumps(ir.to_json(display), indent=2) + "\n"
    path = GOLDEN / f"{name}.ir.json"
    if REGEN:
        path.write_text(text)
    assert text == path.read_text()


def test_scramble_phase_scramble_and_mask_draws_are_pinned():
    check("random", compile_file(GOLDEN / "random.toml").display)


def test_lifetime_draws_are_pinned():
    base = compile_file(GOLDEN / "lifetime.toml").display
    context = manipulations.Context(
        owner="g",
        at=("figure", 0, "manipulations"),
        center=(160.0, 120.0),
        frame_count=base.frame_count,
        samples_per_cycle=base.samples_per_cycle,
        field=base.field,
        segments=(("a", "b"), ("b", "c")),
    )
    dots, applied = manipulate.apply(["lifetime(frames=2, dots=2, seed=3)"], base.dots, context)
    check("lifetime", ir.normalise(replace(base, dots=dots, manipulations=applied)))
