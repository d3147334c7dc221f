"""JavaScript: data for a script, as ``JSON.parse`` of a string literal.

An object literal is code: ``{"__proto__": {...}}`` in one sets the object's
prototype (the key vanishes, and the data reaches every object made from
it).  ``JSON.parse`` makes ``__proto__``, ``constructor`` and ``prototype``
ordinary own properties.  So data becomes a JSON text, and that text a JS
string literal, with ``<``, ``>``, ``&`` and U+2028/U+2029 escaped as well
(a ``</script>`` ends a script element; the separators ended string
literals before ES2019).
"""

from __future__ import annotations

import json
from typing import Any

_UNSAFE = {"<": "\\u003C", ">": "\\u003E", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}


def _escaped(text: str) -> str:
    return "".join(_UNSAFE.get(c, c) for c in text)


def json_text(value: Any) -> str:
    """``value`` as JSON text (non-finite numbers refused), safe inside a script."""
    return _escaped(json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(",", ":")))


def string(text: str) -> str:
    """A JavaScript string literal of ``text``."""
    return _escaped(json.dumps(text, ensure_ascii=False))


def parse_expression(value: Any) -> str:
    """A JavaScript expression whose value is ``value``: ``JSON.parse("...")``."""
    return f"JSON.parse({string(json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(',', ':')))})"
