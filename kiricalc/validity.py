"""Whether a design lies where its materials' constants hold.

The closed form accepts any pre-stretch λ >= 1, and its inverse problems return any root they
find: ``design --hl 0.49999`` can come back with λ = 598. A Mooney-Rivlin fit is only known to
hold over the stretches it was fitted on (:attr:`kiricalc.Material.stretch_range`); beyond them
an answer is arithmetic, not a prediction. This module says where that is.
"""

from __future__ import annotations

import numpy as np

__all__ = ["validity", "stretch_limit"]


def stretch_limit(design):
    """The largest pre-stretch the design's substrate constants were fitted to [-], or None.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> stretch_limit(Design(preset("substrate"), preset("kg"), lam=1.5))
    2.0
    """
    span = design.substrate.stretch_range
    return None if span is None else span[1]


def validity(design, lam=None):
    """Why a design lies outside its materials' fitted range; "" where it lies inside.

    The substrate is pre-stretched by λ: beyond the top of its ``stretch_range`` its
    Mooney-Rivlin constants (and so every stiffness, energy and height) are an extrapolation.
    The kirigami layers are bonded unstretched; their bending strains are small.

    Parameters
    ----------
    design : kiricalc.Design
    lam : float or array_like, optional
        The pre-stretch to judge (an inverse design's answer); the design's own by default.

    Returns
    -------
    reason : str or ndarray of str
        Empty where the design is inside; one per design for array designs.

    Examples
    --------
    >>> from kiricalc import Design, preset
    >>> d = Design(preset("substrate"), preset("kg"), lam=1.5)
    >>> validity(d)
    ''
    >>> validity(d, lam=3.0)
    "lambda = 3 is beyond the substrate's fitted stretch range (1 - 2; material 'substrate')"
    """
    lam = np.asarray(design.lam if lam is None else lam, dtype=float)
    span = design.substrate.stretch_range
    if span is None:
        reasons = np.full(lam.shape, "", dtype=object)
    else:
        lo, hi = span
        reasons = np.array(
            [
                f"lambda = {x:.6g} is beyond the substrate's fitted stretch range "
                f"({lo:g} - {hi:g}; material {design.substrate.name!r})"
                if x > hi
                else ""
                for x in lam.ravel().tolist()
            ],
            dtype=object,
        ).reshape(lam.shape)
    return str(reasons) if reasons.ndim == 0 else reasons
