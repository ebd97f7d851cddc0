"""The interface of an energy term: what :class:`kiricalc.fe.solve.Problem` asks of each.

A term is one part of the total potential energy of a scene (the hyperelastic layers, a body
load, the edge contact). Every term has a ``name`` and gives its energy and residual (the
gradient of its energy with respect to the dofs). For Newton it gives a tangent in one of two
forms: per element (:class:`ElementTangent`: the element matrices, which the discretisation
assembles with the others) or as one sparse dof-level matrix (:class:`SparseTangent`: a term
that couples dofs of different elements). A term without either is treated as having a zero
tangent. A term with a pairing that changes with the state (:class:`PairedTerm`: a contact)
lets Newton freeze it, so that the energy Newton minimises is smooth.

Examples
--------
A constant body force on every dof is an energy term with a zero tangent:

>>> import numpy as np
>>> class Push:
...     name = "push"
...     def energy(self, u): return -float(np.sum(u))
...     def residual(self, u): return -np.ones_like(u)
>>> isinstance(Push(), EnergyTerm), isinstance(Push(), ElementTangent)
(True, False)
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["EnergyTerm", "ElementTangent", "SparseTangent", "PairedTerm"]


@runtime_checkable
class EnergyTerm(Protocol):
    """A part of the total potential energy: ``energy(u)`` [J] and ``residual(u)`` [N], the
    energy's gradient, for a dof vector ``u`` [m] (all dofs, held ones included)."""

    name: str

    def energy(self, u) -> float: ...

    def residual(self, u) -> np.ndarray: ...


@runtime_checkable
class ElementTangent(Protocol):
    """A term whose tangent is per element: ``tangent(u)`` returns (residual, element matrices
    (elements, dofs, dofs)), assembled by the discretisation."""

    def tangent(self, u): ...


@runtime_checkable
class SparseTangent(Protocol):
    """A term whose tangent couples dofs of different elements: ``sparse_tangent(u)`` returns
    (residual, a sparse dof x dof matrix or None)."""

    def sparse_tangent(self, u): ...


@runtime_checkable
class PairedTerm(Protocol):
    """A term with a pairing (which points press on which faces) that Newton freezes.

    ``freeze(u)`` fixes the pairing at ``u`` and says whether it changed; ``stale(u)`` whether
    the frozen pairing may not be that of ``u``; ``thaw()`` lets the next ``freeze`` pair anew.
    """

    def freeze(self, u) -> bool: ...

    def stale(self, u) -> bool: ...

    def thaw(self) -> None: ...
