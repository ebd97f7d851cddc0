"""Contact of the bare substrate's surface with itself and with the kirigami's edge (the cross):
the sampled surface (:mod:`.surface`), the search for the pairs of a state (:mod:`.search`)
and the penalty term on them (:mod:`.penalty`, :class:`EdgeContact`)."""

from .penalty import EdgeContact
from .search import Pairs, find_pairs
from .surface import ContactSurface

__all__ = ["EdgeContact", "ContactSurface", "Pairs", "find_pairs"]
