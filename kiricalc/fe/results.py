"""What an FE run reports: heights, energies, the path, the closed form beside it, VTU files.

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
from dataclasses import dataclass, field

import numpy as np

from .._validate import ArgumentError

__all__ = [
    "LamResult",
    "FEResult",
    "ThresholdResult",
    "pattern_parameters",
    "write_vtu_fields",
    "peak_resident_mb",
]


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
    weight_energy: float | None = None  # potential of the whole structure's weight, g Σ m u_z,
    # against the flat mesh [J] (None: a weightless scene)
    mass: float | None = None  # of the whole structure [kg] (None: a weightless scene)
    factorizations: int | None = None  # tangent factorisations of the run up to this state,
    # its stability check included (a sweep's cost per target is the difference)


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
    copies: int = 1  # copies of the simulated part in the whole structure
    #: whether the states were checked for the bare substrate folding through itself or the
    #: kirigami at every kirigami edge over bare substrate (true where there is none)
    overlap_checked: bool = True
    angle: float | None = None  # the opening of the simulated sector [rad] ("sector" model)
    _substrate_mid: float = field(default=0.0, repr=False)
    built: object = field(default=None, repr=False)  # the build.Model it was solved on
    #: what solved the scene after its own path failed (Scene.run): "imperfection path" (a
    #: trilayer whose buckled branch failed; lam_c and threshold are the flat branch's), "two
    #: substrate layers" (the quick level's retry), or None
    fallback: str | None = None

    def midsurface(self, lam: float | None = None, whole: bool = True) -> np.ndarray:
        """The substrate mid-surface's deformed nodes at ``lam`` (the last reported by default),
        (3, N) [m]; with ``whole``, unfolded from the simulated part into the whole structure by
        its mirror planes (nodes on a plane appear twice)."""
        lam = self.results[-1].lam if lam is None else lam
        if lam not in self.states:
            raise ArgumentError("lam", f"must be a reported pre-stretch {sorted(self.states)}; "
                                f"got {lam!r}")  # fmt: skip
        X = self._disc.nodes
        levels = np.unique(np.round(X[2] / float(self.scene.design.L), 12))
        mid_z = levels[np.argmin(np.abs(levels - self._substrate_mid / float(self.scene.design.L)))]
        on = np.abs(X[2] / float(self.scene.design.L) - mid_z) < 1e-9
        P = (X + self.states[lam].reshape(-1, 3).T)[:, on]
        if not whole or self.model == "full":
            return P
        if self.model in ("quarter", "half"):
            signs = (
                [(1, 1), (-1, 1), (-1, -1), (1, -1)]
                if self.model == "quarter"
                else [(1, 1), (1, -1)]
            )
            return np.hstack([P * np.array([[sx], [sy], [1.0]]) for sx, sy in signs])
        alpha = np.pi / 4 if self.model == "eighth" else self.angle
        r, theta = np.hypot(P[0], P[1]), np.arctan2(P[1], P[0])
        out = []
        for j in range(int(round(2 * np.pi / alpha))):
            # copy j: the part mirrored j times, each time in its own far plane
            t = theta + j * alpha if j % 2 == 0 else (j + 1) * alpha - theta
            out.append(np.vstack([r * np.cos(t), r * np.sin(t), P[2]]))
        return np.hstack(out)

    @property
    def trusted(self) -> bool:
        """False when some reported state passes through itself at a kirigami edge (a pattern
        without that check is trusted as solved: ``overlap_checked`` says so)."""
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
            pattern_parameters=pattern_parameters(self.scene),
            level=self.level,
            dofs=self.dofs,
            elements=self.elements,
            model=self.model,
            effects=sorted(self.scene.effects),
            area_fraction=self.area_fraction,
            copies=self.copies,
            trusted=self.trusted,
            overlap_checked=self.overlap_checked,
            branch=self.branch,
            fallback=self.fallback,
            lam_c=self.lam_c,
            threshold_lam_max=None if self.threshold is None else self.threshold.lam_max,
            solver=self.solver,
            factorizations=self.factorizations,
            volumetric=self.scene.volumetric,
            element=self.scene.element,
            mesh=dataclasses.asdict(self.mesh),
            height_definition="hl_mid: substrate mid-surface max z - min z over L (default); "
            "hl_nodes: all nodes, as the paper's FE",
            weight=self.weight_options(),
            results=[dataclasses.asdict(r) for r in self.results],
            path=[dataclasses.asdict(s) for s in self.path],
            assembled=self.assembled,
            solves=self.solves,
            seconds=self.seconds,
            peak_memory_mb=self.peak_memory_mb,
        )

    def weight_options(self) -> dict | None:
        """g [m/s²] and the mount's radius [m] of a scene with the gravity effect (else None)."""
        if "gravity" not in self.scene.effects:
            return None
        return dict(g=self.scene.g, mount_radius=self.scene.weight.radius(self.scene.design.L))

    def write_vtu(self, path: str, lam: float | None = None):
        """Write the deformed state at ``lam`` (default: the last) for ParaView (needs meshio)."""
        lam = self.results[-1].lam if lam is None else lam
        return write_vtu_fields(self._disc, path, displacement=self.states[lam])


def pattern_parameters(scene) -> dict:
    """The parameters of the scene's pattern (an outline pattern's own; the cross's arm
    width), for the record."""
    if scene.geometry is not None:
        return dict(scene.geometry.parameters)
    return {"w_over_L": scene.w_over_L} if scene.pattern == "cross" else {}


def write_vtu_fields(disc, path: str, **fields):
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
    points : the flat branch's states in increasing λ: λ, the smallest eigenvalue μ of the
        reduced tangent [N/m] and its inertia (negative eigenvalues; None where it was not
        read at that state: the factor at hand was another state's, or μ lay too near zero
        for a factorisation's inertia to tell its sign)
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
            pattern_parameters=pattern_parameters(self.scene),
            level=self.scene.level,
            dofs=self.dofs,
            symmetric=self.symmetric,
            lam_c=self.lam_c,
            lam_max=self.lam_max,
            eigenvalue_slope=self.slope,
            flat_branch=[dataclasses.asdict(p) for p in self.points],
            flat_branch_snaps=[] if self.threshold is None else list(self.threshold.snaps),
            solver=self.solver,
            factorizations=self.factorizations,
            seconds=self.seconds,
        )

    def write_vtu(self, path: str):
        """The flat state at λ_c and its critical mode (max vertical part 1) for ParaView."""
        if self.threshold is None or self.threshold.lam_c is None:
            raise ValueError("there is no critical mode to write: no threshold was found")
        return write_vtu_fields(
            self._disc, path, displacement=self.threshold.state, mode=self.threshold.mode
        )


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
