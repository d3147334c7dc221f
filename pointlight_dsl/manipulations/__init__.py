"""Manipulations of figures and displays (docs/format.md §7.4), seeded and cited.

    dots, provenance = compiler.manipulate.apply(calls, dots, context)

``calls`` is a spec's ``manipulations`` list (strings like
``"scramble(seed=7)"`` or tables ``{op = "scramble", seed = 7}``), applied in
order; ``dots`` are IR dots; the result is new IR dots and one
`ir.Manipulation` record per call (name, parameters, seed), which the
display keeps for ``pldc ir``.  The registry is `MANIPULATIONS`; random
numbers come from `rng.uniform`, a counter-based hash of (seed, place,
index) documented in docs/manipulations.md.
"""

from __future__ import annotations

from .context import Context
from .registry import MANIPULATIONS, Manipulation, Param
from .rng import place_of, uniform

__all__ = ["MANIPULATIONS", "Context", "Manipulation", "Param", "place_of", "uniform"]
