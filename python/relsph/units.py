"""Physical constants and unit conversions of the Python layer (no engine needed).

relsph's interfaces use GeV, fm and fm/c. The engine works in fm-based units internally and
defines the same constant in ``cpp/include/relsph/units.hpp``; ``tests/unit/test_packaging.py``
checks that the two agree, so either side may be used without the other.
"""

from __future__ import annotations

__all__ = ["HBARC"]

#: hbar c in GeV fm (CODATA 2018: 197.3269804 MeV fm)
HBARC: float = 0.1973269804
