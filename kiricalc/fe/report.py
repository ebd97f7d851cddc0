"""Running a scene and reporting it: heights, energies, the path, the closed form beside it, VTU.

Two heights are reported at each pre-stretch:

- ``hl_mid`` (the default): max z − min z of the substrate's mid-surface, over L.
  This is the geometric rise the closed form predicts, and it is 0 for a flat sheet.
- ``hl_nodes``: max z − min z over all nodes, over L, as the paper's FE did. It
  includes the stack's thickness (t/L ≈ 0.11 for the paper's trilayer at
  L = 40 mm), so a flat sheet reads H/L ≈ 0.11.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from .geometry import PATTERNS
from .material import MooneyRivlin, bulk_modulus_for_poisson
from .mesh import LayerSpec, build_mesh
from .model import BodyLoad, Discretisation, HyperelasticLayers
from .overlap import check_edges
from .solve import (
    ContinuationOptions,
    FESolveError,
    NewtonFailure,
    Problem,
    Step,
    continuation,
    newton,
)

__all__ = ["FEResult", "LamResult", "ThresholdResult", "run_scene", "run_threshold"]


@dataclass
class LamResult:
    lam: float
    hl_mid: float
    hl_nodes: float
    H_mid: float
    H_nodes: float
    energy: float  # total strain energy [J] of the simulated part (eighth, quarter, full)
    energy_full: float  # of the whole structure [J]
    energy_by_layer: dict
    hl_closed_form: float  # the design's closed-form H/L at this λ
    ratio: float | None  # hl_mid / hl_closed_form (None where the closed form is flat)
    resolve_iterations: int  # Newton iterations of the re-solve without imperfection
    buckled: bool  # the mid-surface rose by more than half the stack's thickness
    state: str  # "positive" (arm ends above the centre), "negative" or "flat"
    negative_pivots: int | None  # negative eigenvalues of the tangent there (None: unknown)
    stable: bool | None  # no negative eigenvalue: a local minimum of the energy among the
    # states the simulated part admits (None: not known)
    surface_overlap: bool | None = None  # the bare substrate's surface passes through itself or
    # the kirigami's edge (without contact, or past what its
    # penalty holds, beyond (0.03 t_s)² in a section): such a state
    # is not a possible deformation, so H/L and the energy are not
    # trusted (None: the pattern has no such edge)
    fold_depth: float | None = None  # how far that surface folds back under the arm [m]


@dataclass
class FEResult:
    """The outcome of a scene: trusted numbers only (a failed solve raises instead)."""

    scene: object
    level: int
    dofs: int  # unknowns after the mirror planes' constraints
    elements: int
    model: str  # the part simulated: "eighth", "quarter" or "full"
    results: list
    path: list
    assembled: dict
    solves: list
    seconds: dict
    peak_memory_mb: float  # the process's peak resident memory at the end of the run [MiB]
    area_fraction: float
    mesh: object = None  # the MeshPlan used (rows that did not fit beside the tip dropped)
    branch: str = (
        "imperfection"  # how the path left the flat state: "bifurcation" or "imperfection"
    )
    lam_c: float | None = (
        None  # the buckling threshold (bifurcation path; None: none found or a bilayer)
    )
    threshold: object = None  # the stability.Threshold of the bifurcation path (None otherwise)
    solver: str = ""  # the factorisation's back end
    factorizations: int = 0  # tangent factorisations of the whole run
    states: dict = field(default_factory=dict, repr=False)
    _disc: object = field(default=None, repr=False)

    @property
    def trusted(self) -> bool:
        """False when some reported state passes through itself at a kirigami edge."""
        return not any(r.surface_overlap for r in self.results)

    @property
    def hl(self):
        """H/L at the mid-surface per reported λ (the default definition)."""
        return [r.hl_mid for r in self.results]

    def as_dict(self) -> dict:
        d = self.scene.design
        return dict(
            design=dict(
                L=d.L,
                n=d.n,
                stack=d.stack,
                substrate=d.substrate.name,
                kirigami=d.kirigami.name,
                shape=d.shape,
            ),
            pattern=self.scene.pattern,
            level=self.level,
            dofs=self.dofs,
            elements=self.elements,
            model=self.model,
            effects=sorted(self.scene.effects),
            area_fraction=self.area_fraction,
            trusted=self.trusted,
            branch=self.branch,
            lam_c=self.lam_c,
            threshold_lam_max=None if self.threshold is None else self.threshold.lam_max,
            solver=self.solver,
            factorizations=self.factorizations,
            volumetric=self.scene.volumetric,
            element=self.scene.element,
            mesh=dataclasses.asdict(self.mesh),
            height_definition="hl_mid: substrate mid-surface max z - min z over L (default); "
            "hl_nodes: all nodes, as the paper's FE",
            results=[dataclasses.asdict(r) for r in self.results],
            path=[dataclasses.asdict(s) for s in self.path],
            assembled=self.assembled,
            solves=self.solves,
            seconds=self.seconds,
            peak_memory_mb=self.peak_memory_mb,
        )

    def write_vtu(self, path: str, lam: float | None = None):
        """Write the deformed state at ``lam`` (default: the last) for ParaView (needs meshio)."""
        lam = self.results[-1].lam if lam is None else lam
        return _write_vtu(self._disc, path, displacement=self.states[lam])


def _write_vtu(disc, path: str, **fields):
    """The mesh's vertices with dof-vector ``fields`` (node·3 + component) as point data."""
    import meshio

    lmesh = disc.lmesh
    nv = lmesh.points.shape[1]
    data = {name: u.reshape(-1, 3)[:nv] for name, u in fields.items()}  # vertices come first
    # VTK's hexahedron: the bottom face counter-clockwise, then the top face
    cells = (
        ("hexahedron", lmesh.cells[[0, 2, 4, 1, 3, 6, 7, 5]].T)
        if lmesh.element == "hex"
        else ("tetra", lmesh.cells.T)
    )
    meshio.write(
        path,
        meshio.Mesh(
            lmesh.points.T,
            [cells],
            point_data=data,
            cell_data={"layer": [lmesh.layer.astype(np.int32)]},
        ),
    )
    return path


@dataclass
class ThresholdResult:
    """The buckling threshold of a scene (:func:`kiricalc.fe.threshold`).

    lam_c : critical pre-stretch; None when the flat branch stays stable up to ``lam_max``, or
        when the stack has no flat equilibrium to lose (``symmetric`` False: a bilayer bends
        at once, with no threshold)
    points : the flat branch's states: λ, the smallest eigenvalue μ of the reduced tangent
        [N/m] and its inertia (negative eigenvalues)
    """

    scene: object
    symmetric: bool
    lam_c: float | None
    lam_max: float
    points: list
    slope: float | None
    dofs: int
    seconds: dict
    factorizations: int
    solver: str
    threshold: object = field(default=None, repr=False)
    _disc: object = field(default=None, repr=False)

    def as_dict(self) -> dict:
        d = self.scene.design
        return dict(
            design=dict(L=d.L, stack=d.stack, substrate=d.substrate.name, kirigami=d.kirigami.name),
            pattern=self.scene.pattern,
            level=self.scene.level,
            dofs=self.dofs,
            symmetric=self.symmetric,
            lam_c=self.lam_c,
            lam_max=self.lam_max,
            eigenvalue_slope=self.slope,
            flat_branch=[dataclasses.asdict(p) for p in self.points],
            solver=self.solver,
            factorizations=self.factorizations,
            seconds=self.seconds,
        )

    def write_vtu(self, path: str):
        """The flat state at λ_c and its critical mode (max vertical part 1) for ParaView."""
        if self.threshold is None or self.threshold.lam_c is None:
            raise ValueError("there is no critical mode to write: no threshold was found")
        return _write_vtu(
            self._disc, path, displacement=self.threshold.state, mode=self.threshold.mode
        )


def _layers(design):
    t_s = float(design.substrate.thickness)
    t_k = float(design.kirigami.thickness)
    layers = [LayerSpec("kirigami_bottom", t_k, True), LayerSpec("substrate", t_s, False)]
    if design.stack == "trilayer":
        layers.append(LayerSpec("kirigami_top", t_k, True))
    return layers


def _law(material, scene):
    C1, C2 = float(material.C1), float(material.C2)
    K = 2.0 / scene.D1 if scene.D1 is not None else bulk_modulus_for_poisson(C1, C2, scene.poisson)
    return MooneyRivlin(C1, C2, K)


def _constraints(disc, lmesh, model: str):
    """The dof -> unknown map of the model's mirror planes, with no rigid motion left.

    Eighth: u_y = 0 on y = 0 and u_x = u_y (a tie) on x = y. Quarter: u_x = 0 on x = 0 and
    u_y = 0 on y = 0. Full: the centre line held in plane and one axis node held in y. In
    all three the centre of the substrate's mid-plane is held in z.
    """
    from .solve import dof_index

    X = disc.nodes
    L = np.ptp(X[0]) + np.ptp(X[1])
    tol = 1e-9 * L
    fixed = np.zeros((disc.n_nodes, 3), dtype=bool)
    on_x0 = np.abs(X[0]) < tol
    on_y0 = np.abs(X[1]) < tol
    on_diagonal = np.abs(X[0] - X[1]) < tol
    centre = np.flatnonzero(on_x0 & on_y0 & (np.abs(X[2] - lmesh.substrate_mid) < tol))
    if len(centre) != 1:
        raise RuntimeError("the mesh has no node at the centre of the substrate's mid-plane")
    tie = np.zeros(disc.n_nodes, dtype=bool)
    if model == "eighth":
        fixed[on_y0, 1] = True
        fixed[on_x0 & on_y0, 0] = True  # on both planes: u_x = u_y = 0
        tie = on_diagonal & ~on_y0
    elif model == "quarter":
        fixed[on_x0, 0] = True
        fixed[on_y0, 1] = True
    else:
        line = on_x0 & on_y0
        fixed[line, 0] = True
        fixed[line, 1] = True
        axis = np.flatnonzero(on_y0 & (X[0] > tol) & (np.abs(X[2] - lmesh.substrate_mid) < tol))
        fixed[axis[np.argmax(X[0, axis])], 1] = True  # no spin about z
    fixed[centre, 2] = True
    fixed[tie, 1] = True  # numbered below as its node's u_x
    index = dof_index(~fixed.ravel()).reshape(-1, 3)
    index[tie, 1] = index[tie, 0]
    return index.ravel()


def _thinning_shift(disc, lmesh, layers, sub_index):
    """Displacement increment of the flat bonded state when thinning takes λ_a to λ_b.

    The mesh holds the substrate at its natural thickness t_s; bonded at λ it is
    about t_s/λ² thick, and the layers above move down with it. Starting Newton
    from that affine state instead of the last one saves the many damped
    iterations a sudden through-thickness strain would cost.
    """
    bottom = sum(s.thickness for s in layers[:sub_index])
    t_s = layers[sub_index].thickness
    Z = disc.nodes[2]
    inside = np.clip(Z - bottom, 0.0, t_s)  # depth into the substrate, clipped to it

    def z_of(lam):
        z = Z - inside * (1.0 - lam**-2)  # compress the substrate, carry the top down
        return z - (lmesh.substrate_mid - 0.5 * t_s * (1.0 - lam**-2))

    def shift(lam_a, lam_b):
        du = np.zeros((disc.n_nodes, 3))
        du[:, 2] = z_of(lam_b) - z_of(lam_a)
        return du.ravel()

    return shift


@dataclass
class _Model:
    """One discretisation of a scene: mesh, terms and the problem they make."""

    pattern: object
    plan: object
    layers: list
    sub_index: int
    lmesh: object
    disc: object
    hyper: object
    load: object
    problem: object
    thickness: float


def build_model(scene) -> _Model:
    design = scene.design
    L = float(design.L)
    effects = scene.effects
    model = scene.symmetry_model if "symmetry" in effects else "full"
    pattern = (
        PATTERNS[scene.pattern](L, model=model)
        if scene.pattern == "full"
        else PATTERNS["cross"](L, w_over_L=scene.w_over_L, model=model)
    )
    plan = scene.mesh_plan()
    layers = [
        dataclasses.replace(
            s, sublayers=plan.substrate_sublayers if s.name == "substrate" else plan.sublayers
        )
        for s in _layers(design)
    ]
    strips = None
    if plan.kind == "strips":
        from .strips import room_beside_the_tip

        # the rows run to the arm's tip, where the substrate's edge passes close by
        plan = dataclasses.replace(
            plan, rows=tuple(r for r in plan.rows if r < 0.8 * room_beside_the_tip(pattern))
        )
        strips = (plan.across, plan.rows)
    lmesh = build_mesh(pattern, layers, plan.h, plan.edge, strips, element=scene.element)
    disc = Discretisation(lmesh)
    sub_index = [i for i, s in enumerate(layers) if s.name == "substrate"][0]
    kir_law, sub_law = _law(design.kirigami, scene), _law(design.substrate, scene)
    materials = {i: (sub_law if i == sub_index else kir_law) for i in range(len(layers))}
    hyper = HyperelasticLayers(
        disc, materials, sub_index, thinning="thinning" in effects, volumetric=scene.volumetric
    )
    terms = [hyper]
    load = None
    thickness = sum(s.thickness for s in layers)
    if "imperfection" in effects and scene.imperfection > 0 and scene.branch == "imperfection":
        # scaled by the plate's bending stiffness, so its deflection is a similar fraction of the
        # thickness for any L/t: q ~ μ t³/L⁴ per unit area, over the thickness t
        q = scene.imperfection * sub_law.mu * (thickness / L) ** 3 / L
        load = BodyLoad(disc, np.array([0.0, 0.0, q]), name="imperfection load")
        terms.append(load)
    if "contact" in effects and pattern.edge_segments:
        from .contact import EdgeContact

        terms.append(EdgeContact(disc, pattern, layers, modulus=sub_law.mu))
    free = _constraints(disc, lmesh, model)
    # residual tolerance relative to μ t²: small enough to resolve the imperfection load and
    # bending forces of thin stacks (which scale with t³), large enough to reach in float64
    problem = Problem(
        disc,
        terms,
        free,
        force_scale=sub_law.mu * thickness**2,
        length_scale=L,
        solver=scene.solver,
    )
    return _Model(pattern, plan, layers, sub_index, lmesh, disc, hyper, load, problem, thickness)


def peak_resident_mb() -> float:
    """The process's peak resident memory so far [MiB] (0.0 where the OS does not say).

    Process-wide: it holds the interpreter, the imports and the factor's memory inside the
    solver library (which Python's own allocation tracing does not see, and tracing slows
    every allocation); a run after a larger one in the same process reports that one's peak.

    >>> peak_resident_mb() >= 0.0
    True
    """
    try:
        import resource
    except ImportError:  # not on Windows
        return 0.0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 2**10  # bytes there, KiB on Linux


def _axis_nodes(disc, lmesh, L):
    """The substrate mid-surface's centre node and the one farthest out on the x axis."""
    mid = np.abs(disc.nodes[2] - lmesh.substrate_mid) < 1e-9 * L
    centre = int(
        np.flatnonzero(
            mid & (np.abs(disc.nodes[0]) < 1e-9 * L) & (np.abs(disc.nodes[1]) < 1e-9 * L)
        )[0]
    )
    on_axis = np.flatnonzero(mid & (np.abs(disc.nodes[1]) < 1e-9 * L))
    return mid, centre, int(on_axis[np.argmax(disc.nodes[0, on_axis])])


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
    _, centre, axis_end = _axis_nodes(disc, built.lmesh, float(scene.design.L))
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
        th.points,
        th.slope,
        problem.unknowns,
        dict(setup=t_setup, solve=total - t_setup, total=total),
        problem.linear.factorizations,
        problem.linear.name,
        th,
        disc,
    )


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
    mid, centre, axis_end = _axis_nodes(disc, lmesh, L)
    closed = design.with_prestretch(lam=np.array(scene.lams)).predict()
    closed_hl = np.atleast_1d(closed.hl)
    results, states, solves = [], {}, []
    opts = ContinuationOptions(max_iter=scene.max_iter, min_step=scene.min_step)

    def measure(lam, u, iterations):
        x = disc.nodes + u.reshape(-1, 3).T
        H_nodes = float(np.ptp(x[2]))
        H_mid = float(np.ptp(x[2][mid]))
        rise = float(x[2][axis_end] - x[2][centre])
        state = "flat" if H_mid <= 0.5 * thickness else ("positive" if rise > 0 else "negative")
        by_layer = hyper.energy_by_layer(u)
        total = sum(by_layer.values())
        k = scene.lams.index(lam)
        ref = float(closed_hl[k])
        # an equilibrium may be a saddle (e.g. past a symmetry-breaking bifurcation): the
        # tangent's inertia says whether it is a minimum
        negative = problem.inertia(u)
        edges = check_edges(disc, u, pattern, built.layers)
        results.append(
            LamResult(
                lam,
                H_mid / L,
                H_nodes / L,
                H_mid,
                H_nodes,
                total,
                total * pattern.copies,
                by_layer,
                ref,
                (H_mid / L) / ref if ref > 0 else None,
                iterations,
                bool(H_mid > 0.5 * thickness),
                state,
                negative,
                None if negative is None else negative == 0,
                None if edges is None else edges.overlap,
                None if edges is None else edges.fold_depth,
            )
        )
        states[lam] = u

    def on_target(lam, u, path):
        if load is None:
            measure(lam, u, 0)
            return
        load.scale = 0.0
        try:
            # may have to fall back a long way (to flat, below the threshold): a generous budget
            u_clean, rep = newton(
                problem, u, max_iter=opts.snap_iter, rtol=opts.rtol, patience=opts.snap_iter
            )
        except NewtonFailure as err:
            raise FESolveError(
                f"re-solve without the imperfection did not converge ({err})",
                lam,
                path[-1].lam,
                u,
                path,
            ) from None
        finally:
            load.scale = 1.0
        solves.append(f"re-solve without imperfection at lam = {lam:g}")
        path.append(
            Step(lam, rep.iterations, rep.residual, rep.energy, "re-solve without imperfection")
        )
        measure(lam, u_clean, rep.iterations)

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
                on_stop=lambda lam, u, steps: measure(lam, u, 0),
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
                        on_target=lambda lam, u, steps: measure(lam, u, 0),
                        progress=progress,
                        max_iter=2 * scene.max_iter,
                        min_ds=scene.min_step,
                    )
                except FESolveError as err:
                    err.path = path + err.path
                    raise
                path += steps
        elif "prestretch" in effects:
            shift = (
                _thinning_shift(disc, lmesh, built.layers, built.sub_index)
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
        raise
    results.sort(key=lambda r: r.lam)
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
    )
