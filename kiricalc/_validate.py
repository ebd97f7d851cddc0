"""Argument checks shared by the closed-form functions.

Every public function validates its inputs here so that a bad value fails
loudly with one sentence naming the argument, its valid range and the value,
instead of propagating NaN or inf through a vectorised computation.
"""

from __future__ import annotations

import numpy as np


class InternalError(RuntimeError):
    """A failure of kiricalc itself, whatever the input: a bug to report, never the caller's
    mistake (the command line exits with status 1, not the bad-input status 2)."""


class ArgumentError(ValueError):
    """A bad argument: which one (``argument``) and what is wrong with it (``detail``).

    ``str()`` is the sentence "argument 'L' must be > 0 m; got -1.0". A caller that exposes the
    argument under another name (a command-line option, a file's column) says the same with
    :meth:`phrased`, without parsing the text.

    Examples
    --------
    >>> err = ArgumentError("L", "must be > 0 m; got -1.0")
    >>> str(err)
    "argument 'L' must be > 0 m; got -1.0"
    >>> err.phrased("option --L")
    'option --L must be > 0 m; got -1.0'
    """

    def __init__(self, argument: str, detail: str, *, element=None):
        self.argument, self.detail, self.element = argument, detail, element
        if " + " in argument:  # a condition on a sum: "arguments 'C1' + 'C2'"
            subject = "arguments " + " + ".join(f"'{a}'" for a in argument.split(" + "))
        else:
            subject = f"argument '{argument if element is None else f'{argument}[{element}]'}'"
        super().__init__(self.phrased(subject))

    def phrased(self, subject: str) -> str:
        """The message with ``subject`` (e.g. "option --L") in place of "argument 'L'"."""
        return f"{subject}{'' if self.detail.startswith(':') else ' '}{self.detail}"


def _describe(name: str, value: np.ndarray, bad: np.ndarray, rule: str, unit: str) -> ArgumentError:
    unit_txt = f" {unit}" if unit else ""
    if value.ndim == 0:
        return ArgumentError(name, f"must be {rule}{unit_txt}; got {value.item()!r}")
    index = np.unravel_index(int(np.argmax(bad)), bad.shape)
    idx = index[0] if len(index) == 1 else tuple(int(i) for i in index)
    count = int(np.count_nonzero(bad))
    more = f" ({count} bad elements)" if count > 1 else ""
    return ArgumentError(
        name, f"must be {rule}{unit_txt}; got {value[index].item()!r} at element [{idx}]{more}"
    )


def as_float(name: str, value) -> np.ndarray:
    """Convert to a float64 array, rejecting what is not a real number."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArgumentError(
            name, f"must be a real number or array of them; got {value!r}"
        ) from None
    return arr


def check(
    name: str,
    value,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> np.ndarray:
    """Return ``value`` as a finite float64 array inside the given interval.

    Raises
    ------
    ValueError
        naming ``name``, the interval and the first offending value.
    """
    arr = as_float(name, value)
    finite = np.isfinite(arr)
    if not finite.all():
        raise _describe(name, arr, ~finite, "finite (not NaN or inf)", "")
    if lo is not None:
        bad = arr <= lo if lo_open else arr < lo
        if bad.any():
            rule = f"> {lo:g}" if lo_open else f">= {lo:g}"
            if hi is not None:
                rule = _interval(lo, hi, lo_open, hi_open)
            raise _describe(name, arr, bad, rule, unit)
    if hi is not None:
        bad = arr >= hi if hi_open else arr > hi
        if bad.any():
            rule = f"< {hi:g}" if hi_open else f"<= {hi:g}"
            if lo is not None:
                rule = _interval(lo, hi, lo_open, hi_open)
            raise _describe(name, arr, bad, rule, unit)
    return arr


def _interval(lo, hi, lo_open, hi_open) -> str:
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def positive(name: str, value, unit: str = "") -> np.ndarray:
    return check(name, value, lo=0.0, lo_open=True, unit=unit)


def nonnegative(name: str, value, unit: str = "") -> np.ndarray:
    return check(name, value, lo=0.0, unit=unit)


def poisson(nu) -> np.ndarray:
    return check("nu", nu, lo=-1.0, hi=0.5, lo_open=True)


def fraction(name: str, value) -> np.ndarray:
    return check(name, value, lo=0.0, hi=1.0)


def mooney_rivlin(C1, C2) -> tuple[np.ndarray, np.ndarray]:
    """Check the Mooney-Rivlin constants: finite, with C1 + C2 > 0 (positive shear modulus)."""
    c1 = check("C1", C1)
    c2 = check("C2", C2)
    total = c1 + c2
    bad = total <= 0
    if bad.any():
        b = np.broadcast_to(bad, total.shape)
        if total.ndim == 0:
            raise ArgumentError(
                "C1 + C2",
                f"must be > 0 Pa (positive shear modulus); got C1 + C2 = {total.item()!r}",
            )
        raise _describe("C1 + C2", total, b, "> 0", "Pa")
    return c1, c2


def prestrain(lam, eps) -> np.ndarray:
    """The pre-strain ε = λ − 1 from exactly one of ``lam`` or ``eps``.

    Computing in ε keeps full relative precision near λ = 1, where λ − 1
    formed from a double λ has already lost digits.
    """
    if (lam is None) == (eps is None):
        raise ValueError(
            "give exactly one of 'lam' (stretch, >= 1) or 'eps' (pre-strain "
            f"lam - 1, >= 0); got lam={lam!r}, eps={eps!r}"
        )
    if eps is not None:
        return check("eps", eps, lo=0.0)
    return check("lam", lam, lo=1.0) - 1.0


def scalar_or_array(x):
    """Return a Python float for 0-d results, the array otherwise."""
    arr = np.asarray(x)
    return float(arr) if arr.ndim == 0 else arr
