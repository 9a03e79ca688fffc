"""``KEY=VALUE`` assignments of the command line: one parser for ``--set`` and ``--stream``.

``split_assignment`` splits the text at its first ``=`` into the dotted key's parts and the raw value
text, and says what the text must look like when it does not (``min_parts``: how many dotted parts
the key needs, 2 for ``STREAM.FIELD``). What the value means is the caller's: ``--set`` coerces the
raw text to the type of the value it replaces (``scenarios.base.coerce_value``), ``--stream`` reads it
with :func:`literal` (``true``/``false``, ``none``/``null``, a number, comma-separated numbers, else
the text itself).

>>> split_assignment("wrench.rate_hz=500", what="stream override", form="STREAM.FIELD=VALUE", min_parts=2)
(['wrench', 'rate_hz'], '500')
>>> literal("1,2"), literal("true"), literal("abc")
([1.0, 2.0], True, 'abc')

Comma-separated names are split by :func:`split_list`, which leaves commas inside brackets alone, so a
learner called ``OMKC(S,D)`` stays one item:

>>> split_list("OM-ELM, OMKC(S,D)")
['OM-ELM', 'OMKC(S,D)']
"""

from __future__ import annotations

from typing import Any

__all__ = ["split_assignment", "literal", "split_list"]


def split_assignment(text: str, *, what: str, form: str, min_parts: int = 1,
                     error: type[Exception] = ValueError) -> tuple[list[str], str]:
    """``(key parts, raw value)`` of ``"a.b.c=value"``; ``error(f"{what} {text!r} must look like {form}")``
    when there is no ``=`` or the key has fewer than ``min_parts`` dotted parts."""
    key, sep, raw = text.partition("=")
    parts = key.split(".")
    if not sep or len(parts) < min_parts:
        raise error(f"{what} {text!r} must look like {form}")
    return [p.strip() for p in parts], raw


def literal(raw: str) -> Any:
    """The value a ``--stream`` text stands for: a boolean, ``None``, a float, a list of floats, or the text."""
    raw = raw.strip()
    if raw.lower() in ("true", "false"):
        return raw.lower() == "true"
    if raw.lower() in ("none", "null"):
        return None
    try:
        return [float(v) for v in raw.split(",")] if "," in raw else float(raw)
    except ValueError:
        return raw


_OPENING = {"(": ")", "[": "]", "{": "}"}


def split_list(text: str, sep: str = ",", *, what: str | None = None,
               error: type[Exception] = ValueError) -> list[str]:
    """The stripped items of ``text`` split at every ``sep`` outside brackets.

    Names such as ``OMKC(S,D)`` hold the separator; splitting at every comma would cut them in two.
    An unbalanced bracket leaves the rest of the text as one item (the caller's check of the names
    then reports it). Without ``what`` empty items are dropped; with it (the flag or key the text
    came from, for the message) an empty item, as in ``60,,64`` or ``60,``, raises ``error``. A text
    with nothing in it gives ``[]`` either way: whether a list may be empty is the caller's to say.

    >>> split_list("60,,64", what="--notes")
    Traceback (most recent call last):
    ...
    ValueError: --notes '60,,64': item 2 of 3 is empty; separate the items with single commas
    """
    items, depth, start = [], [], 0
    for i, ch in enumerate(text):
        if ch in _OPENING:
            depth.append(_OPENING[ch])
        elif depth and ch == depth[-1]:
            depth.pop()
        elif ch == sep and not depth:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    stripped = [item.strip() for item in items]
    if what is not None and len(stripped) > 1:
        for i, item in enumerate(stripped):
            if not item:
                raise error(f"{what} {text!r}: item {i + 1} of {len(stripped)} is empty; separate the items "
                            f"with single commas")
    return [item for item in stripped if item]
