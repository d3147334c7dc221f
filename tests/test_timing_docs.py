"""docs/timing.md's worked example runs and prints what the page shows."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "timing.md"


def test_the_worked_example_prints_what_the_docs_show():
    text = DOC.read_text()
    code, shown = re.search(r"```python\n(.*?)```\n\nprints\n\n```\n(.*?)```", text, re.S).groups()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=DOC.parent.parent)
    assert out.returncode == 0, out.stderr
    assert out.stdout == shown
