"""Newton's safeguard for small jumps of the energy (a contact penalty's pairing changes)."""

import numpy as np

from kiricalc.fe.solve import _across_a_jump


class Bowl:
    """E = ½|v|² plus ``jump`` wherever v₀ < ``at``: the minimum sits past the jump."""

    def __init__(self, jump, at=0.3):
        self.jump, self.at = jump, at

    def energy(self, v):
        return 0.5 * float(v @ v) + (self.jump if v[0] < self.at else 0.0)

    def residual(self, v):
        return np.array(v, dtype=float)


def test_a_small_jump_is_crossed_where_the_residual_is_smallest():
    u = np.array([1.0, 0.0])
    bowl = Bowl(jump=1e-6)
    # the full Newton step reaches the minimum, past the jump: energy 1e-6 above 0.5
    alpha = _across_a_jump(bowl, u, -u, bowl.energy(u), 1.0, tolerance=1e-5)
    assert alpha == 1.0


def test_a_large_jump_is_not_crossed():
    u = np.array([1.0, 0.0])
    bowl = Bowl(jump=1.0)
    # past the jump the energy rises by 0.5 of 0.5: far above the tolerance, and short of it
    # (v₀ >= 0.3) the residual falls, so the best admissible step stops before the jump
    alpha = _across_a_jump(bowl, u, -u, bowl.energy(u), 1.0, tolerance=1e-5)
    assert alpha is not None and 1 - alpha >= 0.3
    assert _across_a_jump(bowl, u, -u, bowl.energy(u), 1e-3, tolerance=1e-5) is None
