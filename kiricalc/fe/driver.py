"""The driver of a scene: build its model, run its path in λ, measure each reported state.

:func:`run_scene` follows the scene's path (the flat branch to the threshold and the buckled
branch past it, or continuation under the imperfection load) and reports an
:class:`~kiricalc.fe.results.FEResult`; :func:`run_threshold` follows the flat branch only.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from .build import build_model, thinning_shift
from .measure import axis_nodes, measure_state
from .results import FEResult, ThresholdResult, peak_resident_mb
from .solve import (
    ContinuationOptions,
    FESolveError,
    NewtonFailure,
    Step,
    continuation,
    newton,
    snap_budget,
)
from .threads import one_blas_thread

__all__ = ["run_scene", "run_threshold"]


@one_blas_thread
def run_threshold(scene, lam_max: float = 3.0, progress=None) -> ThresholdResult:
    """The flat branch of ``scene`` and its critical pre-stretch (a bilayer: none)."""
    t_start = time.perf_counter()
    if not scene.symmetric:
        return ThresholdResult(
            scene, False, None, lam_max, [], None, 0, dict(setup=0.0, solve=0.0, total=0.0), 0, ""
        )
    from .stability import find_threshold, mirror_map

    # the flat branch is contact-free (verify checks its state at λ_c against the contact term):
    # the contact's surface grid is not built
    scene = scene.replace(path="bifurcation").without("contact")
    built = build_model(scene)
    disc, problem = built.disc, built.problem
    _, centre, axis_end = axis_nodes(disc, built.lmesh, float(scene.design.L))
    t_setup = time.perf_counter() - t_start

    def set_lam(lam):
        built.hyper.lam = lam

    th = find_threshold(
        problem,
        set_lam,
        lam_max=lam_max,
        amplitude=0.25 * built.thickness,
        mirror=mirror_map(disc.nodes, built.lmesh.substrate_mid, float(scene.design.L)),
        orient=lambda v: float(v[3 * axis_end + 2] - v[3 * centre + 2]),
        progress=progress,
    )
    total = time.perf_counter() - t_start
    return ThresholdResult(
        scene,
        True,
        th.lam_c,
        lam_max,
        sorted(th.points, key=lambda q: q.lam),  # solved in the search's order
        th.slope,
        problem.unknowns,
        dict(setup=t_setup, solve=total - t_setup, total=total),
        problem.linear.factorizations,
        problem.linear.name,
        th,
        disc,
    )


@one_blas_thread
def run_scene(scene, progress=None) -> FEResult:
    """Build and solve ``scene``; see :class:`kiricalc.fe.Scene`."""
    t_start = time.perf_counter()
    design = scene.design
    L = float(design.L)
    effects = scene.effects
    built = build_model(scene)
    pattern, lmesh, disc, hyper, problem, thickness, load = (
        built.pattern,
        built.lmesh,
        built.disc,
        built.hyper,
        built.problem,
        built.thickness,
        built.load,
    )
    t_setup = time.perf_counter() - t_start

    # the state's sign is read along an arm: the mid-surface node farthest out on the x axis
    mid, centre, axis_end = axis_nodes(disc, lmesh, L)
    closed = design.with_prestretch(lam=np.array(scene.lams)).predict()
    closed_hl = np.atleast_1d(closed.hl)
    results, states, solves = [], {}, []
    opts = ContinuationOptions(max_iter=scene.max_iter, min_step=scene.min_step)

    weight, weight_steps = built.weight, []
    if weight is not None:
        weight.scale = 0.0  # the path is solved weightless; each reported state with its weight

    def resolved(term, during, lam, u, path, what):
        """``u`` solved again with ``term.scale`` at ``during`` (restored after), by Newton with
        a generous budget (it may fall a long way: to flat, below the threshold)."""
        before, term.scale = term.scale, during
        try:
            return newton(
                problem, u, max_iter=opts.snap_iter, rtol=opts.rtol, patience=opts.snap_iter
            )
        except NewtonFailure as err:
            last = path[-1].lam if path else lam
            raise FESolveError(f"{what} did not converge ({err})", lam, last, u, path) from None
        finally:
            term.scale = before

    def measure(lam, u, iterations, path=None):
        if weight is not None:
            u, rep = resolved(weight, 1.0, lam, u, path or [], "re-solve with the sheet's weight")
            solves.append(f"re-solve with the weight at lam = {lam:g}")
            # kept apart from the path's own steps, which its predictor reads
            weight_steps.append(
                Step(lam, rep.iterations, rep.residual, rep.energy, "re-solve with weight")
            )
            iterations += rep.iterations
            weight.scale = 1.0  # measured as weighed
        ref = float(closed_hl[scene.lams.index(lam)])
        try:
            results.append(measure_state(built, lam, u, iterations, ref, (mid, centre, axis_end)))
        finally:
            if weight is not None:
                weight.scale = 0.0
        states[lam] = u

    def on_target(lam, u, path):
        if load is None:
            measure(lam, u, 0, path)
            return
        u_clean, rep = resolved(load, 0.0, lam, u, path, "re-solve without the imperfection")
        solves.append(f"re-solve without imperfection at lam = {lam:g}")
        path.append(
            Step(lam, rep.iterations, rep.residual, rep.energy, "re-solve without imperfection")
        )
        measure(lam, u_clean, rep.iterations, path)

    def set_lam(lam):
        hyper.lam = lam

    threshold = None

    # a failure part-way keeps the targets already reached on the error (``.results``), so a
    # sweep that stalls at its last λ still answers for the others
    try:
        if "prestretch" in effects and scene.branch == "bifurcation":
            from .stability import find_threshold, follow_branch, mirror_map

            def orient(v):
                return float(v[3 * axis_end + 2] - v[3 * centre + 2])

            solves.insert(0, "flat branch from lam = 1 to the threshold")
            mirror = mirror_map(disc.nodes, lmesh.substrate_mid, L)
            threshold = find_threshold(
                problem,
                set_lam,
                orient=orient,
                amplitude=0.25 * thickness,
                mirror=mirror,
                lam_max=max(3.0, scene.lams[-1]),
                stops=scene.lams,
                on_stop=lambda lam, u, steps: measure(lam, u, 0, steps),
                progress=progress,
            )
            path = list(threshold.steps)
            above = [x for x in scene.lams if threshold.lam_c is not None and x > threshold.lam_c]
            if above:
                solves.append(f"switch onto the buckled branch at lam_c = {threshold.lam_c:.6g}")
                try:
                    _, steps = follow_branch(
                        problem,
                        set_lam,
                        threshold,
                        above,
                        orient=orient,
                        mirror=mirror,
                        on_target=lambda lam, u, steps: measure(lam, u, 0, steps),
                        progress=progress,
                        max_iter=2 * scene.max_iter,
                        min_ds=scene.min_step,
                        snap_iter=snap_budget(scene.max_iter),
                    )
                except FESolveError as err:
                    err.path = path + err.path
                    raise
                path += steps
        elif "prestretch" in effects:
            shift = (
                thinning_shift(disc, lmesh, built.layers, built.sub_index)
                if "thinning" in effects
                else None
            )
            solves.insert(0, "continuation in lam from 1")
            _, path = continuation(
                problem,
                set_lam,
                scene.lams,
                options=opts,
                on_target=on_target,
                progress=progress,
                shift=shift,
            )
        else:
            # without the pre-stretch effect the laminate stays at λ = 1 whatever λ is reported
            set_lam(1.0)
            u0, rep = newton(problem, np.zeros(disc.ndof), max_iter=scene.max_iter)
            solves.append("static solve at lam = 1 (no pre-stretch effect)")
            path = [Step(1.0, rep.iterations, rep.residual, rep.energy, "static")]
            for lam in scene.lams:
                on_target(lam, u0, path)
    except FESolveError as err:
        err.results = sorted(results, key=lambda r: r.lam)
        err.lam_c = None if threshold is None else threshold.lam_c
        # a study that goes on from the targets reached (kiricalc.fe.modes) needs the model
        err.built, err.states, err.threshold, err.scene = built, states, threshold, scene
        raise
    finally:
        if weight is not None:
            weight.scale = 1.0  # the model as built: weighed (states and snaps solve on it)
    path = path + weight_steps
    results.sort(key=lambda r: r.lam)
    for r in results:
        if r.stable is False:
            # the buckled branch leaves a saddle by a descent; a state reported as one is
            # an equilibrium the path could not leave, and must not pass for a shape
            warnings.warn(
                f"the state at lambda = {r.lam:g} is a saddle ({r.negative_pivots} negative "
                "eigenvalue(s) of the tangent): an equilibrium, not a stable shape",
                UserWarning,
                stacklevel=2,
            )
    seconds = dict(
        setup=t_setup,
        solve=time.perf_counter() - t_start - t_setup,
        total=time.perf_counter() - t_start,
    )
    peak = peak_resident_mb()
    return FEResult(
        scene,
        scene.level,
        problem.unknowns,
        lmesh.cells.shape[1],
        pattern.model,
        results,
        path,
        dict(problem.assembled),
        solves,
        seconds,
        peak,
        pattern.area_fraction,
        built.plan,
        scene.branch if "prestretch" in effects else "static",
        None if threshold is None else threshold.lam_c,
        threshold,
        problem.linear.name,
        problem.linear.factorizations,
        states,
        disc,
        copies=pattern.copies,
        overlap_checked=_edges_checked(pattern, built.layers),
        angle=pattern.angle,
        _substrate_mid=lmesh.substrate_mid,
        built=built,
    )


def _edges_checked(pattern, layers) -> bool:
    """Whether the fold check watched every run of kirigami edge over bare substrate (true
    where there is none): a run too short or too crowded for a band goes unchecked."""
    from .edges import chain_count, edge_bands
    from .overlap import substrate_thickness

    if not len(pattern.edge_segments):
        return True
    return len(edge_bands(pattern, substrate_thickness(layers))) == chain_count(pattern)
