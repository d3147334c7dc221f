"""The one check of every bad-input golden case (tests/bad, tests/bad_designs)."""

import os
from pathlib import Path

REGEN = bool(os.environ.get("PLDC_REGEN_GOLDEN"))


def assert_refused_as_recorded(r, name: str, expected: Path, tmp_path: Path, out: Path) -> None:
    """Exit 2, no traceback, nothing written, every line names the file, and the
    words are those recorded in ``expected`` (PLDC_REGEN_GOLDEN=1 records them)."""
    if REGEN:
        expected.write_text(r.err)
    assert r.code == 2
    assert "Traceback" not in r.err
    assert not out.exists() and not list(tmp_path.iterdir())
    lines = r.err.splitlines()
    assert lines and all(line.startswith(f"{name}:") for line in lines), r.err
    assert r.err == expected.read_text()
