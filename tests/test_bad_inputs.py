"""The corpus of bad inputs in tests/bad/: each spec beside the messages it must give.

Every one exits 2, prints one line per problem naming the file and the
place, no traceback, and writes no output.  Regenerate the expected files
with PLDC_REGEN_GOLDEN=1 and read the diff.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from refusal_helpers import assert_refused_as_recorded

BAD = Path(__file__).parent / "bad"


def cases() -> list[str]:
    # Subfolders hold corpora of other commands (fit/: bad recordings; designs/:
    # test_bad_designs.py's).
    specs = {p.name for p in BAD.iterdir() if p.suffix != ".expected" and not p.is_dir()}
    # An expected file with no spec beside it is a path that cannot be read.
    missing = {p.name[: -len(".expected")] for p in BAD.glob("*.expected")} - specs
    return sorted(specs | missing)


def test_corpus_is_large():
    assert len(cases()) >= 30


@pytest.mark.parametrize("name", cases())
def test_bad_input(pldc, tmp_path, monkeypatch, name):
    monkeypatch.chdir(BAD)
    out = tmp_path / "out.csv"
    r = pldc("compile", name, "--backend", "csv", "-o", out)
    assert_refused_as_recorded(r, name, BAD / f"{name}.expected", tmp_path, out)


def test_check_reports_every_problem_of_every_file(pldc):
    r = pldc("check", BAD)
    assert r.code == 2
    named = {line.split(":", 1)[0] for line in r.err.splitlines()[:-1]}
    specs = {c for c in cases() if (BAD / c).suffix in (".toml", ".json") and (BAD / c).exists()}
    designs = {f"designs/{p.name}" for p in (BAD / "designs").glob("*.toml")}
    assert {Path(p).relative_to(BAD).as_posix() for p in named} == specs | designs
    total = len(specs | designs)
    assert r.err.splitlines()[-1] == f"pldc check: {total} specs, {total} with problems"
    assert sum(1 for line in r.err.splitlines() if "many-problems.toml" in line) >= 4


def test_earlier_output_is_not_lost(pldc, tmp_path):
    out = tmp_path / "keep.csv"
    out.write_text("precious")
    r = pldc("compile", BAD / "nan.toml", "-b", "csv", "-o", out)
    assert r.code == 2 and out.read_text() == "precious"
    assert list(tmp_path.iterdir()) == [out]
