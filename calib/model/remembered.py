"""Fits made once within a context, for ``auto``, which asks for some of them twice.

Where the channels add, the ``lut``'s base is exactly ``matrix-shaper``'s fit (and
``lut-para``'s ``matrix-para``'s), fold by fold; within :func:`remembered_fits` the second
request is given the first's result, and the warnings it gave again.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import warnings
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["remembered", "remembered_fits"]

Result = TypeVar("Result")

#: The fits :func:`remembered_fits` keeps: key → (result, the warnings it gave).
_REMEMBERED: contextvars.ContextVar[
    dict[bytes, tuple[Any, tuple[warnings.WarningMessage, ...]]] | None
] = contextvars.ContextVar("remembered_fits", default=None)


@contextlib.contextmanager
def remembered_fits() -> Iterator[None]:
    """Within this context a fit to the same readings, options and start is made once."""
    token = _REMEMBERED.set({})
    try:
        yield
    finally:
        _REMEMBERED.reset(token)


def _key(label: object, arrays: tuple[ArrayLike | None, ...]) -> bytes:
    digest = hashlib.blake2b(repr(label).encode())
    for array in arrays:
        if array is None:
            digest.update(b"-")
        else:
            digest.update(np.ascontiguousarray(array, dtype=float).tobytes())
            digest.update(repr(np.shape(array)).encode())
    return digest.digest()


def remembered(
    label: object, arrays: tuple[ArrayLike | None, ...], make: Callable[[], Result]
) -> Result:
    """Return ``make()``, or within :func:`remembered_fits` its result for these inputs.

    ``label`` (its ``repr``) and ``arrays`` (their values and shapes) are what the result
    depends on. A result given again gives its warnings again.
    """
    memory = _REMEMBERED.get()
    if memory is None:
        return make()
    key = _key(label, arrays)
    if key not in memory:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = make()
        memory[key] = (result, tuple(caught))
    result, given = memory[key]
    for record in given:
        warnings.warn_explicit(record.message, record.category, record.filename, record.lineno)
    return result
