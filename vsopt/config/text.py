"""Short, bounded excerpts of user values for messages.

A message that quotes a value must not grow with it: a list of a million points
(or an alias bomb that slipped past the loader's limits) would otherwise be
formatted in full, taking minutes and gigabytes before the user sees one line.
"""

from __future__ import annotations

import reprlib

#: The longest excerpt of a value put into a message, in characters.
EXCERPT_CHARS = 60

_REPR = reprlib.Repr()
_REPR.maxlevel = 2
_REPR.maxlist = _REPR.maxtuple = _REPR.maxset = _REPR.maxdict = 4
_REPR.maxstring = EXCERPT_CHARS
_REPR.maxlong = 30
_REPR.maxother = EXCERPT_CHARS


def excerpt(value, limit: int = EXCERPT_CHARS) -> str:
    """``repr(value)`` cut to about ``limit`` characters, in work bounded by ``limit``.

    Only the first few items of a container and the ends of a long string are
    looked at (:mod:`reprlib`), so the cost does not depend on the value's size.

    Examples
    --------
    >>> excerpt("235 mm")
    "'235 mm'"
    >>> len(excerpt(list(range(10**6)))) < 70
    True
    """
    try:
        text = _REPR.repr(value)
    except Exception:  # a value whose repr fails: say what it is, not what it holds
        text = f"<{type(value).__name__}>"
    if len(text) > limit:
        half = (limit - 3) // 2
        text = text[:half] + "..." + text[-half:]
    return text
