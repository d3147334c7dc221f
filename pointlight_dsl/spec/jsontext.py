"""JSON spec text decoded, a key written twice in one object refused.

json's own decoder keeps the last of two equal keys; the object hook that
finds them costs a Python call a table, a third of reading a spec of
thousands of dots.  `json_quick` decodes with the C scanner alone and
shows from a count of the text that no key can be written twice; only a
text it cannot clear so is decoded again with the hook (`parser.parse_document`).
"""

from __future__ import annotations

import gc
import json
from typing import Any

from .limits import depth_and_keys


def json_quick(text: str) -> tuple[Any, bool | None]:
    """(document, nested too deeply) by json's C scanner alone, when that is
    sure to say what the checked decoding says; (None, None): decode it the
    checked way (a syntax error, or a key that may be written twice).

    Every key in JSON text is followed by a ':', so the text holds at least
    as many ':' as the objects hold keys written; when the decoded tables
    hold as many keys as the text has ':' at all, no key was written twice
    (a ':' inside a string, or a key repeated, makes the count fall short,
    and then the object hook decides, one call a table)."""
    # Decoded JSON holds no reference cycles: the cyclic collector, run again
    # and again as thousands of tables are made and walked, would find nothing.
    paused = gc.isenabled()
    gc.disable()
    try:
        doc = json.loads(text)
        deep, keys = depth_and_keys(doc)
    except (ValueError, RecursionError):  # reported by the checked way, in its order
        return None, None
    finally:
        if paused:
            gc.enable()
    if deep:
        return None, None  # the checked way: whatever it meets first
    return (doc, False) if keys == text.count(":") else (None, None)


class DuplicateKey(ValueError):
    pass


def no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):  # rare: find the key written twice
        seen: set[str] = set()
        for key, _ in pairs:
            if key in seen:
                raise DuplicateKey(key)
            seen.add(key)
    return out
