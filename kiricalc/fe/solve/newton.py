"""Newton with a line search, and continuation in the pre-stretch; honest failures.

A solve that does not converge raises :class:`FESolveError` carrying the last
converged pre-stretch and state: no number it does not trust leaves this module.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..terms import ElementTangent, PairedTerm, SparseTangent

#: Newton's iterations at DEBUG level (``logging.getLogger("kiricalc.fe.solve")``)
log = logging.getLogger(__name__)

__all__ = [
    "FESolveError",
    "Problem",
    "NewtonReport",
    "newton",
    "newton_fixed",
    "snap_budget",
    "continuation",
    "Step",
]


class FESolveError(RuntimeError):
    """The FE solve failed.

    Attributes
    ----------
    lam_failed : the pre-stretch at which it failed
    lam_converged : the last pre-stretch that converged (1.0 if none did)
    state : displacement at ``lam_converged`` (numpy array, interleaved node·3 + component)
    reason : why (no convergence within the iterations, line search, step too small, ...)
    path : the steps that did converge
    """

    def __init__(self, reason, lam_failed, lam_converged, state, path):
        self.reason = reason
        self.lam_failed = lam_failed
        self.lam_converged = lam_converged
        self.state = state
        self.path = path
        super().__init__(
            f"FE solve failed at lam = {lam_failed:.6g}: {reason}; last converged "
            f"lam = {lam_converged:.6g} (its state is in .state)"
        )


class NewtonFailure(Exception):
    """One Newton solve failed; the continuation cuts its step (never seen by users)."""


def dof_index(free) -> np.ndarray:
    """The map dof -> unknown (−1: held at 0) from a boolean mask of free dofs, or the map."""
    free = np.asarray(free)
    if free.dtype == bool:
        index = np.full(free.shape, -1, dtype=np.int64)
        index[free] = np.arange(int(free.sum()))
        return index
    return free.astype(np.int64)


@dataclass
class Problem:
    """The sum of the energy terms a scene asked for, on the unknowns the constraints leave.

    ``terms`` follow :class:`kiricalc.fe.terms.EnergyTerm` (and give their tangent per element,
    :class:`~kiricalc.fe.terms.ElementTangent`, or as one sparse matrix,
    :class:`~kiricalc.fe.terms.SparseTangent`; a :class:`~kiricalc.fe.terms.PairedTerm` has its
    pairing frozen by Newton).

    ``free`` is a boolean mask of the free dofs (the others held at 0) or a map dof ->
    unknown (−1: held at 0; dofs sharing an unknown are tied), see :func:`dof_index`.
    ``weights`` (one per dof, 1 by default) scale the ties: dof d is ``weights[d]`` times its
    unknown, so u = T q with T[d, index[d]] = weights[d]. A mirror plane at angle α to the
    x axis ties u_x = cos α·s and u_y = sin α·s to one unknown s (a sector's second plane).
    """

    disc: object
    terms: list
    free: np.ndarray
    force_scale: float  # a force [N] that sets the residual tolerance
    length_scale: float  # a length [m] that sets the displacement tolerance
    solver: str | None = None  # the factorisation's back end (kiricalc.fe.linear)
    weights: np.ndarray | None = None  # dof -> its factor on its unknown (None: all 1)

    def __post_init__(self):
        from ..linear import TangentSolver

        self.index = dof_index(self.free)
        self._kept = np.flatnonzero(self.index >= 0)
        self.unknowns = int(self.index.max()) + 1
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            if w.shape != self.index.shape or not np.all(w[self._kept] != 0):
                raise ValueError("weights must hold one non-zero factor per free dof")
            # all ones is the plain map: its cheaper paths are kept
            self.weights = None if np.all(w[self._kept] == 1.0) else w
        self.disc.set_dofs(self.index, self.weights)
        self.assembled = {t.name: 0 for t in self.terms}
        self.linear = TangentSolver(self.solver)
        self._union = None  # the grown sparsity pattern (see _on_union_pattern)
        self.factored_state = None  # the state whose tangent was factored last (see inertia)
        from scipy.sparse import csr_matrix

        # T, the sparse map of the unknowns to the dofs (u = T q), for dof-level matrices
        w = np.ones(len(self._kept)) if self.weights is None else self.weights[self._kept]
        self.reduction = csr_matrix(
            (w, (self._kept, self.index[self._kept])),
            shape=(len(self.index), self.unknowns),
        )

    @property
    def pairs(self) -> bool:
        """Whether a term has a pairing that Newton freezes (a contact), see :func:`newton`."""
        return any(isinstance(t, PairedTerm) for t in self.terms)

    def freeze(self, u) -> bool:
        """Fix every term's pairing at the state ``u`` (terms without one: nothing); returns
        whether some pairing changed (the tangent last factored is then another problem's)."""
        changed = False
        for t in self.terms:
            if isinstance(t, PairedTerm):
                changed = bool(t.freeze(u)) or changed
        if changed:
            self.factored_state = None
        return changed

    def inertia(self, u, rtol: float = 1e-6) -> int | None:
        """How many eigenvalues of the reduced tangent at ``u`` are negative (None: unknown).

        A converged Newton solve factored the tangent at its last iterate, which lies within
        about the solver's tolerance of ``u``: that factor's inertia is taken when the iterate
        is within ``rtol``·length_scale of ``u`` (the two differ only where an eigenvalue lies
        that close to zero, a state singular to solver precision). Otherwise the tangent at
        ``u`` is factored.
        """
        ref = self.factored_state
        if (
            ref is not None
            and self.linear.negative is not None
            and ref.shape == u.shape
            and np.abs(u - ref).max() <= rtol * self.length_scale
        ):
            return self.linear.negative
        _, K = self.residual_tangent(u)
        negative = self.linear.negative_pivots(K)
        self.factored_state = np.array(u, copy=True)
        return negative

    def hold_crossed(self) -> bool:
        """Let every paired term keep the pairs its last freeze found passed through unpaired
        (``hold_crossed``, where a term has it); returns whether any had such pairs."""
        held = False
        for t in self.terms:
            hold = getattr(t, "hold_crossed", None) if isinstance(t, PairedTerm) else None
            held = bool(hold is not None and hold()) or held
        return held

    def release(self):
        """Let the paired terms drop what :meth:`hold_crossed` kept."""
        for t in self.terms:
            release = getattr(t, "release", None) if isinstance(t, PairedTerm) else None
            if release is not None:
                release()

    def stale(self, u) -> bool:
        """Whether some term's frozen pairing may not be the one of ``u``."""
        return any(t.stale(u) for t in self.terms if isinstance(t, PairedTerm))

    def reduce(self, R) -> np.ndarray:
        """Tᵀ R: a dof vector (residual) on the unknowns."""
        k = self._kept
        r = R[k] if self.weights is None else R[k] * self.weights[k]
        return np.bincount(self.index[k], weights=r, minlength=self.unknowns)

    def expand(self, q) -> np.ndarray:
        """T q: the unknowns as a dof vector (displacement)."""
        k = self._kept
        u = np.zeros(len(self.index))
        u[k] = q[self.index[k]] if self.weights is None else q[self.index[k]] * self.weights[k]
        return u

    def restrict(self, u) -> np.ndarray:
        """q with T q = u for a dof vector u in the range of T (tied dofs equal, held ones 0);
        with weights, the least-squares q = (TᵀT)⁻¹ Tᵀ u."""
        k = self._kept
        if self.weights is None:
            q = np.zeros(self.unknowns)
            q[self.index[k]] = u[k]
            return q
        w = self.weights[k]
        num = np.bincount(self.index[k], weights=w * u[k], minlength=self.unknowns)
        return num / np.bincount(self.index[k], weights=w * w, minlength=self.unknowns)

    def energy(self, u) -> float:
        return sum(t.energy(u) for t in self.terms)

    def residual_tangent(self, u):
        R = np.zeros(self.disc.ndof)
        Ke, extra = None, []
        for t in self.terms:
            self.assembled[t.name] += 1
            if isinstance(t, ElementTangent):
                r, k = t.tangent(u)
                R += r
                Ke = k if Ke is None else Ke + k
            elif isinstance(t, SparseTangent):
                # a term that couples dofs of different elements (contact): a dof-level matrix
                r, k = t.sparse_tangent(u)
                R += r
                if k is not None:
                    extra.append(k)
            else:
                R += t.residual(u)
        K = self.disc.sparse(Ke)
        if extra or self._union is not None:
            K = self._on_union_pattern(
                K, [(self.reduction.T @ k @ self.reduction).tocsc() for k in extra]
            )
        return self.reduce(R), K

    def _on_union_pattern(self, K, extras):
        """K plus the pairing terms' matrices, on one sparsity pattern that only grows.

        A contact's pairing couples other unknowns at almost every iteration; a factorisation
        that keeps its symbolic analysis (PARDISO) needs the pattern to stay the same, so the
        pattern is the union of the elements' and of every pairing's seen so far (explicit zeros
        where a pair is not active now).
        """
        from scipy.sparse import csc_matrix

        n = K.shape[0]
        if self._union is None:
            keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(K.indptr)) * n + K.indices
            self._main_keys = keys
            self._union = keys
            self._main_slots = np.arange(len(keys))
            self._union_arrays = (K.indices.astype(np.int32), K.indptr.astype(np.int32))
        parts = []
        for X in extras:
            X.sum_duplicates()
            parts.append(
                (np.repeat(np.arange(n, dtype=np.int64), np.diff(X.indptr)) * n + X.indices, X.data)
            )
        for keys, _ in parts:
            pos = np.minimum(np.searchsorted(self._union, keys), len(self._union) - 1)
            new = np.unique(keys[self._union[pos] != keys])
            if len(new):
                self._union = np.insert(self._union, np.searchsorted(self._union, new), new)
                # each element entry moves up by the number of new keys before it
                self._main_slots = self._main_slots + np.searchsorted(new, self._main_keys)
                cols, rows = np.divmod(self._union, n)
                indptr = np.r_[0, np.cumsum(np.bincount(cols, minlength=n))]
                self._union_arrays = (rows.astype(np.int32), indptr.astype(np.int32))
        data = np.zeros(len(self._union))
        data[self._main_slots] = K.data
        for keys, values in parts:
            data[np.searchsorted(self._union, keys)] += values
        indices, indptr = self._union_arrays
        return csc_matrix((data, indices, indptr), shape=(n, n), copy=False)

    def residual(self, u):
        return self.reduce(sum(t.residual(u) for t in self.terms))


@dataclass
class NewtonReport:
    iterations: int
    residual: float
    energy: float
    chords: int = 0  # of the iterations, those that reused the last factor (no factorisation)

    @property
    def newton_steps(self) -> int:
        """Iterations that assembled and factored the tangent: what a path's step size reads
        (a chord step costs a small part of one)."""
        return self.iterations - self.chords


def newton(
    problem: Problem,
    u0,
    *,
    max_iter=30,
    rtol=1e-9,
    line_search=True,
    patience=6,
    max_rounds=10,
    damped=False,
    chord=0.0,
    chord_lead=None,
    polish=False,
):
    """Minimise the problem's energy from ``u0``; returns (u, NewtonReport).

    Converged when the reduced residual is below ``rtol``·force_scale (:func:`newton_fixed`
    does the iterations). A contact penalty's energy jumps where a slave's pairing changes, and
    no step along the Newton direction may then lower it. For a problem with a pairing
    (``problem.pairs``) Newton therefore works on the pairing frozen at its start, a smooth
    energy; this loop around it finds the pairing afresh at the converged state, and returns the
    state only if the residual is below tolerance with that pairing too; otherwise Newton goes
    on from there with it, for at most ``max_rounds`` new pairings and ``max_iter`` iterations
    in all. A pairing is searched afresh only where the surfaces have moved since the last
    search by more than its terms' ``stale`` test allows (each search costs about one
    iteration). ``chord`` and ``chord_lead`` are the contractions that let a step reuse the last
    factor, and ``polish`` ends a chord on one Newton step (:func:`newton_fixed`; by default
    no chord).

    Raises
    ------
    NewtonFailure
        when it does not converge in ``max_iter`` iterations, the line search stalls or the
        pairing does not settle.
    """
    u = np.array(u0, dtype=float)
    if not problem.pairs:
        return newton_fixed(
            problem,
            u,
            max_iter=max_iter,
            rtol=rtol,
            line_search=line_search,
            patience=patience,
            damped=damped,
            chord=chord,
            chord_lead=chord_lead,
            polish=polish,
        )
    release = getattr(problem, "release", lambda: None)
    release()
    try:
        return _newton_paired(
            problem, u, max_iter, rtol, line_search, patience, max_rounds, damped, chord,
            chord_lead, polish,
        )  # fmt: skip
    finally:
        release()  # what a restart held is the solve's own


def _newton_paired(problem, u, max_iter, rtol, line_search, patience, max_rounds, damped,
                   chord, chord_lead, polish):  # fmt: skip
    """:func:`newton`'s rounds of frozen pairings (its text)."""
    tol = rtol * problem.force_scale
    # a problem that cannot tell (a stand-in without ``stale``) is searched every time
    stale = getattr(problem, "stale", lambda u: True)
    hold = getattr(problem, "hold_crossed", None)
    if stale(u):
        problem.freeze(u)
    start = u.copy()
    used, rounds, chords, restarts = 0, 0, 0, 0
    while True:
        u, rep = newton_fixed(
            problem,
            u,
            max_iter=max_iter - used,
            rtol=rtol,
            line_search=line_search,
            patience=patience,
            damped=damped,
            chord=chord,
            chord_lead=chord_lead,
            polish=polish,
        )
        used += rep.iterations
        chords += rep.chords
        if not stale(u):
            return u, NewtonReport(used, rep.residual, rep.energy, chords)
        # converged on the frozen pairing: is it the state's own?
        problem.freeze(u)
        rnorm = float(np.linalg.norm(problem.residual(u)))
        log.debug("re-paired contact: residual %.3e N", rnorm)
        if rnorm <= tol:
            return u, NewtonReport(used, rnorm, problem.energy(u), chords)
        if hold is not None and restarts < MAX_RESTARTS and hold():
            # points passed through a surface they were not paired with: Newton's path went
            # through the contact, and from this side it cannot find its way back out. Solve
            # again from the start, with those points paired from the first step
            restarts += 1
            log.debug("contact missed during the solve: restart %d from its start", restarts)
            u = start.copy()
            problem.freeze(u)
            continue
        rounds += 1
        if rounds > max_rounds:
            raise NewtonFailure(
                f"the contact pairing did not settle in {max_rounds} re-pairings "
                f"(residual {rnorm:.3e} N)"
            )


#: how often :func:`newton` solves again from its start when points passed through a contact
#: surface unpaired (each time with them paired)
MAX_RESTARTS = 2


def _damped_direction(problem: Problem, K, r, sigma: float):
    """−(K + σD)⁻¹ r with D the tangent's diagonal magnitudes and σ >= the given one, raised
    until K + σD has no negative pivot (the step of a Levenberg-Marquardt minimiser); returns
    (step, σ)."""
    from scipy.sparse import diags

    d = np.abs(K.diagonal())
    d = np.maximum(d, 1e-12 * d.max())
    while True:
        A = K if sigma == 0.0 else (K + diags(sigma * d, format="csc")).tocsc()
        try:
            du = -problem.linear.solve(A, r)
        except RuntimeError:
            du = None  # exactly singular: damp more
        negative = problem.linear.negative
        if du is not None and (negative == 0 or (negative is None and float(r @ du) < 0)):
            return du, sigma
        sigma = max(4.0 * sigma, 1e-4)
        if sigma > 1e8:
            raise NewtonFailure("the damped tangent stays indefinite")


#: where a solve takes chord steps (a state's solve on the buckled branch; newton_fixed's
#: ``chord`` and ``chord_lead``): a chord step (the last factor again: no tangent, no
#: factorisation) follows a full Newton step that shrank the residual to at most
#: CHORD_LEAD of its value, and the chord goes on while each of its steps shrinks it to at
#: most CHORD_CONTRACTION. The lead is loose because a first chord step is a cheap trial (one
#: back-substitution, and the next step is Newton's if it fails), and on a buckled sheet
#: Newton's later steps often shrink the residual only two- or threefold: correcting the soft
#: bending mode stretches the mid-surface, and leaves a residual in the stiff membrane modes,
#: which are nearly linear, so that the same factor removes most of it. The chord itself stays
#: strict: a stale factor that converges slowly costs more steps than a fresh one
CHORD_CONTRACTION = 0.25
CHORD_LEAD = 0.75


def _polished(problem: Problem, u, rnorm: float, energy: float):
    """One Newton step from the converged ``u`` when it lowers the residual: (u, ‖r‖, energy).
    The factor is then that of the state before the step, within the step's length of it."""
    r, K = problem.residual_tangent(u)
    try:
        du_free = -problem.linear.solve(K, r)
    except RuntimeError:
        return u, rnorm, energy
    problem.factored_state = u
    u_new = u + problem.expand(du_free)
    r_new = float(np.linalg.norm(problem.residual(u_new)))
    if not r_new < rnorm:
        return u, rnorm, energy
    e_new = problem.energy(u_new)
    return (u_new, r_new, e_new) if np.isfinite(e_new) else (u, rnorm, energy)


def newton_fixed(problem: Problem, u0, *, max_iter=30, rtol=1e-9, line_search=True, patience=6,
                 damped=False, chord=0.0, chord_lead=None, polish=False):  # fmt: skip
    """Newton on the problem as it stands (a frozen contact pairing stays frozen); returns
    (u, NewtonReport). :func:`newton` is the solve to call: it re-pairs around this.

    The line search backtracks on the energy (Armijo); an uphill Newton direction (an
    indefinite tangent past a bifurcation) is reversed first. Once energy changes are at
    round-off level, a step that lowers the residual is accepted. It gives up early when, after
    ``patience`` iterations, the residual is above its first value: a continuation then cuts
    its step at once, and a solve that is still converging may use all of ``max_iter``.

    ``damped`` makes it a descent to a minimum from a state that is none (past a fold, where
    the sheet jumps): each step solves (K + σD) du = −r with σ raised until K + σD is positive
    definite, lowered fourfold after a full step and raised after a cut one, so that far from
    a minimum it goes downhill and near one it is Newton again (σ = 0). A damped step that
    would need cutting below a sixteenth is not taken: σ rises sixteenfold and the step is
    solved again from the same state (a Levenberg-Marquardt rejection, one iteration).

    Near the solution the tangent barely changes between iterates, and its factorisation costs
    more than the rest of an iteration. So after a Newton step that shrank the residual to at
    most ``chord_lead`` of its value (and took the full step; None: ``chord``), the next one
    reuses the last factor (a chord step of modified Newton, converging linearly at a rate set
    by the tangent's change); the chord goes on while its steps shrink the residual to at most
    ``chord`` of its value, and the first that does not, or that needs a shorter step, hands
    back to full Newton. ``chord=0`` (the default) turns it off:
    a chord ends just below the tolerance, where Newton's last step lands far below it, and
    it leaves an older factor for whatever reads the last one next. ``polish`` answers both:
    a solve that converged on a chord step takes one more Newton step from there (the
    tangent at the converged state, factored: what a stability check of it needs anyway).
    Damped steps never reuse a factor (theirs is K + σD).
    """
    u = np.array(u0, dtype=float)
    tol = rtol * problem.force_scale
    energy = problem.energy(u)
    if not np.isfinite(energy):
        raise NewtonFailure("the initial guess inverts elements")
    first = None
    sigma = 0.0
    previous = None  # the residual before the last step, when that step may lead a chord
    chords, on_chord = 0, False  # on_chord: the last step was a chord step
    lead = chord if chord_lead is None else chord_lead
    kept = None  # (r, K) at the state whose damped step the energy rejected
    for it in range(max_iter + 1):
        # after a rejected damped step the state, and so its residual, are those kept
        r = problem.residual(u) if kept is None else kept[0]
        rnorm = float(np.linalg.norm(r))
        log.debug("iteration %d: residual %.3e N, energy %.9e J", it, rnorm, energy)
        if rnorm <= tol:
            if polish and on_chord and problem.factored_state is not None:
                u, rnorm, energy = _polished(problem, u, rnorm, energy)
            return u, NewtonReport(it, rnorm, energy, chords)
        first = rnorm if first is None else first
        if it == max_iter:
            break
        if it >= patience and rnorm > first:
            # damped steps without progress: cutting the continuation step is cheaper
            raise NewtonFailure(f"residual not decreasing after {it} iterations ({rnorm:.3e} N)")
        # a chord goes on at the chord's rate; a Newton step leads one at the lead's
        needed = chord if on_chord else lead
        du_free, on_chord = None, False
        if kept is not None:
            # the last damped step was rejected at this very state: its tangent again, damped more
            K, kept = kept[1], None
            du_free, sigma = _damped_direction(problem, K, r, sigma)
        elif (
            not damped
            and previous is not None
            and rnorm <= needed * previous
            and problem.factored_state is not None
        ):
            du_free = problem.linear.solve_with_last_factor(-r)
            if du_free is None or not np.all(np.isfinite(du_free)):
                du_free = None
            else:
                chords, on_chord = chords + 1, True
        if du_free is None:
            r, K = problem.residual_tangent(u)
            if damped:
                du_free, sigma = _damped_direction(problem, K, r, sigma)
            else:
                try:
                    du_free = -problem.linear.solve(K, r)
                except RuntimeError as err:  # exactly singular tangent
                    problem.factored_state = None
                    raise NewtonFailure(f"singular tangent ({err})") from None
            # the factor's inertia is the state's only when it is K's own (not K + σD)
            problem.factored_state = u if sigma == 0.0 else None
        du = problem.expand(du_free)
        slope = float(r @ du_free)
        if slope > 0:
            # an indefinite tangent (past a bifurcation) made Newton point uphill: go downhill,
            # so the path stays on the branch the imperfection chose
            du, slope = -du, -slope
        alpha = 1.0
        round_off = abs(slope) <= 1e-10 * problem.force_scale * problem.length_scale
        e_trial = None
        rejected = False
        while line_search:
            e_trial = problem.energy(u + alpha * du)
            if np.isfinite(e_trial):
                if e_trial <= energy + 1e-4 * alpha * slope:
                    break
                # near convergence energy changes sink below round-off: judge by the residual
                if round_off and np.linalg.norm(problem.residual(u + alpha * du)) < rnorm:
                    break
            alpha *= 0.5
            if damped and alpha < 1.0 / 16:
                rejected = True  # a damped step this far off: damp it more instead
                break
            if alpha < 1.0 / 1024:
                raise NewtonFailure(
                    f"line search stalled at iteration {it + 1} (residual {rnorm:.3e} N)"
                )
        if rejected:
            # Levenberg-Marquardt: the energy rejects the step, so the tangent is trusted less
            # (σ up), and the state stays where it is for the next, shorter and steeper one
            sigma = max(16.0 * sigma, 1e-3)
            if sigma > 1e8:
                raise NewtonFailure(
                    f"the damped step finds no descent at iteration {it + 1} "
                    f"(residual {rnorm:.3e} N)"
                )
            kept = (r, K)
            previous = None
            continue
        if alpha < 1.0:
            log.debug("line search: step %g", alpha)
        if damped:
            # a full step: trust the tangent more; a cut one: less
            full = 0.25 * sigma if sigma > 1e-6 else 0.0
            sigma = full if alpha == 1.0 else max(4 * sigma, 1e-4)
        # a full step may lead (or continue) a chord; a shortened one hands back to Newton
        previous = rnorm if alpha == 1.0 and chord > 0 else None
        u = u + alpha * du
        # the accepted trial's energy is the new state's (the pairing is frozen meanwhile)
        energy = problem.energy(u) if e_trial is None else e_trial
        if not np.isfinite(energy):
            raise NewtonFailure("a Newton step inverted elements")
    raise NewtonFailure(f"no convergence in {max_iter} iterations (residual {rnorm:.3e} N)")


@dataclass
class Step:
    lam: float
    iterations: int
    residual: float
    energy: float
    kind: str = "continuation"  # or "re-solve without imperfection"


def snap_budget(max_iter: int) -> int:
    """Newton's iterations for following a snap to another branch: the continuation's 80 at the
    default 25 a step, in that proportion for another budget (a starved solve stays starved).

    >>> snap_budget(25), snap_budget(1)
    (80, 3)
    """
    return max(int(max_iter), round(3.2 * max_iter))


@dataclass
class ContinuationOptions:
    first_step: float = 0.025
    max_step: float = 0.3
    min_step: float = 1e-3
    max_iter: int = 25
    easy_iterations: int = 5
    rtol: float = 1e-8
    path_rtol: float = 1e-5
    snap_iter: int = 80


def continuation(
    problem: Problem,
    set_lam,
    targets,
    *,
    u0=None,
    options=None,
    on_target=None,
    progress=None,
    shift=None,
):
    """Follow the equilibrium path from λ = 1 through the sorted ``targets``.

    The path-following engine (:mod:`kiricalc.fe.solve.engine`) in natural steps in λ: a
    tangent predictor to second order (the curvature from the tangent's change since the state
    before; a bilayer's arms curl faster than λ grows, and the first-order guess overshoots),
    steps that grow after an easy solve and halve after a failed one, the states between
    targets solved to ``path_rtol`` and the targets to ``rtol``. Where even the smallest step
    fails the path may have passed a fold: Newton with ``snap_iter`` iterations follows the
    snap from the last state to the next stable branch (a "snap" step), and the path goes on
    from there.

    Parameters
    ----------
    problem : Problem
    set_lam : callable(lam) that puts λ into the problem's terms
    targets : increasing pre-stretches at which ``on_target(lam, u, path)`` is called
    u0 : the state at λ = 1 (zeros by default)
    options : ContinuationOptions
    progress : optional callable(lam) after each converged step
    shift : accepted for the callers' sake and not used: the path's tangent at λ = 1 (a solve
        with the factor there) predicts the flat reference's motion as well as it does

    Returns
    -------
    u, path : the state at the last target and the list of :class:`Step`

    Raises
    ------
    FESolveError
        with the last converged λ and state when the step size falls below ``min_step``.
    """
    from .adapter import ProblemSystem
    from .engine import PathFailure, PathOptions, follow
    from .strategies import ProblemNewton

    opts = options or ContinuationOptions()
    u = np.zeros(problem.disc.ndof) if u0 is None else np.array(u0, dtype=float)
    path: list[Step] = []
    set_lam(1.0)
    try:
        # the state at λ = 1 (only the imperfection acts) has no smaller step to fall back to:
        # the full budget, and no early exit
        budget = max(opts.max_iter, opts.snap_iter)
        u, rep = newton(problem, u, max_iter=budget, rtol=opts.rtol, patience=budget)
    except NewtonFailure as err:
        raise FESolveError(str(err), 1.0, 1.0, u, path) from None
    path.append(Step(1.0, rep.iterations, rep.residual, rep.energy))
    system = ProblemSystem(problem, set_lam, rtol=opts.rtol)
    targets = [float(t) for t in targets]
    if not targets:
        return u, path
    engine_options = PathOptions(
        method="natural", predictor="tangent2",
        # a smallest step above the first (a starved solve) starts there
        step=max(opts.first_step, opts.min_step),
        max_step=max(opts.max_step, opts.first_step, opts.min_step), min_step=opts.min_step,
        grow=1.5,
        easy=opts.easy_iterations, hard=10**6, events=False, reuse=1e-6,
        jump_step=opts.min_step,
    )  # fmt: skip

    def on_state(state):
        lam = float(state.p)
        if state.kind == "start":
            return
        kind = "snap" if state.kind == "jump" else "continuation"
        residual = float("nan") if state.residual is None else float(state.residual)
        path.append(Step(lam, state.iterations, residual, state.energy, kind))
        if progress is not None:
            progress(lam)
        if on_target is not None and (state.kind == "target" or lam == targets[-1]):
            on_target(lam, system.u(state.x), path)
            set_lam(lam)  # on_target solved at this λ with its own loads; λ stays

    newton_between = ProblemNewton(max_iter=opts.max_iter, rtol=opts.path_rtol)
    at_targets = ProblemNewton(max_iter=opts.max_iter, rtol=opts.rtol)
    # a starved solve stays starved: the snap's budget in proportion to the steps'
    budget = min(opts.snap_iter, snap_budget(opts.max_iter))
    snap = ProblemNewton(max_iter=budget, patience=budget, rtol=opts.path_rtol)
    try:
        followed = follow(system, system.q(u), 1.0, p_end=targets[-1], targets=targets[:-1],
                          options=engine_options, strategy=newton_between,
                          target_strategy=at_targets, on_state=on_state, jump=snap)  # fmt: skip
    except PathFailure as err:
        set_lam(float(err.last.p))
        raise FESolveError(
            f"continuation step fell below {opts.min_step:g} ({err.reason})",
            float(err.p_failed), float(err.last.p), system.u(err.last.x), path,
        ) from None  # fmt: skip
    set_lam(float(followed.last.p))
    return system.u(followed.last.x), path
