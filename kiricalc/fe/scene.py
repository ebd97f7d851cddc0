"""What to simulate: a design, a pattern, a mesh level, the pre-stretches, and the effects.

Effects are separate terms or steps, built only when the scene names them, so
a scene pays only for what it asks. The result records which terms were
assembled and which solves ran. Known effects:

- ``prestretch``: the substrate's elastic deformation F·M(λ), continued from λ = 1;
  without it the laminate stays at λ = 1.
- ``thinning``: the substrate's natural thickness is t_s, so the bonded
  substrate is about t_s/λ² thick (as the paper's FE input); without it the
  bonded substrate is t_s thick (the closed form's assumption).
- ``imperfection``: for a stack without mirror symmetry about the substrate's mid-plane (a
  bilayer), a small upward body load during the continuation that picks the "positive"
  state (arms up); it is removed and the state re-solved before anything is measured. A
  trilayer needs none: its flat state is an equilibrium at every λ, so the path follows that
  flat branch to the buckling threshold λ_c and switches onto the buckled branch along the
  critical mode (``path``, :mod:`kiricalc.fe.stability`).
- ``contact``: the bare substrate's surface beside the kirigami's long edges may not pass
  through itself or through the kirigami's side face (a penalty, :mod:`kiricalc.fe.contact`).
  Without it the crease that forms there passes through the kirigami once the substrate has
  two or more element layers (the results say so: ``surface_overlap``; docs/fe.md).
- ``symmetry``: simulate one part of the pattern bounded by its mirror planes: an eighth
  (y = 0 and x = y; the default), a quarter (x = 0 and y = 0) or a half (y = 0), by
  ``symmetry_model``. The state must then share those symmetries.

The effects are registered in :mod:`kiricalc.fe.effects`, each with its default and the builder
of its terms (docs/architecture.md, "add an effect").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .._validate import ArgumentError
from ..design import Design
from .effects import EFFECTS as _REGISTRY
from .gravity import STANDARD_GRAVITY
from .mesh import ELEMENTS
from .model import VOLUMETRIC

__all__ = [
    "Scene",
    "LEVELS",
    "MeshLevel",
    "MeshPlan",
    "EFFECTS",
    "DEFAULT_POISSON",
    "WeightOptions",
]


@dataclass(frozen=True)
class MeshLevel:
    """One mesh level, in units of the design: lengths over L, row depths over t_s.

    h : target edge length of the bare substrate away from the kirigami, over L
    edge : element length along the kirigami's edges over bare substrate, over L
    across : elements across the arm's half width (strip meshes)
    rows : depths of the thin rows of bare substrate beside the arm, over the substrate's
        natural thickness t_s (strip meshes)
    sublayers : element layers through each kirigami layer
    substrate : element layers through the substrate; None: twice ``sublayers``. Tetrahedra
        need an even number, so that they split mirror-symmetrically about the substrate's
        mid-plane (mesh.extrude): an odd one is rounded up for them
    """

    h: float
    edge: float
    across: int
    rows: tuple
    sublayers: int
    substrate: int | None = None


#: rows beside the arm: the bare substrate bends over about its own thickness there (docs/fe.md);
#: their depths over t_s, 0.2 and 0.32 mm for the paper's substrate (the deepest must stay clear
#: of the substrate's edge beside the arm's tip, 0.4 mm away there)
ROWS = (0.18, 0.29)
#: mesh level -> MeshLevel; level 0 is the closed form. The cross is meshed with a structured arm
#: and thin rows beside it ("strips", mesh_kind), where the error sits, and every planar cell is
#: cut into quadrilaterals for the hexahedra (so the element lengths are half of these).
#: Level 1 spends its cells along the arm and few in the bulk, whose size barely matters, with one
#: element layer through the substrate: too stiff to crease at the arm's edge, so the quick check
#: does not follow the crease's advance (docs/fe.md); its row is the shallower one, beside which
#: the single layer does not snap before λ = 2 on the reference cross (with the deeper one it
#: snaps near 1.97). Level 2 refines the bulk, has both rows and two substrate layers, level 3
#: halves its length along the arm, and level 4 is level 1's planar mesh with the deeper row and
#: four substrate layers: 3 and 4 make the reference of docs/accuracy.md.
LEVELS = {
    1: MeshLevel(1 / 5, 1 / 12, 1, ROWS[:1], 1, 1),
    2: MeshLevel(1 / 12, 1 / 12, 1, ROWS, 1),
    3: MeshLevel(1 / 12, 1 / 24, 1, ROWS, 1),
    4: MeshLevel(1 / 5, 1 / 12, 1, ROWS[-1:], 1, 4),
}
#: the quick level's element layers through the substrate of an outline pattern with a strip
#: (of bare substrate or kirigami) narrower than NARROW substrate thicknesses
#: (Pattern.narrowest_gap): such a strip buckles locally, which one quadratic layer is too
#: stiff in bending to follow. The lotus's 2 mm rim beyond its petals wrinkles first: its λ_c
#: is 1.68 with one layer, 1.5335 with two, the standard level's 1.534
OUTLINE_QUICK_SUBSTRATE = 2
NARROW = 3.0
MESH_KINDS = ("strips", "graded")
LEVEL_NAMES = {"quick": 1, "standard": 2, "fine": 3, "finest": 4}


@dataclass(frozen=True)
class MeshPlan:
    """The mesh a scene asks for, in metres (Scene.mesh_plan).

    kind : "strips" (the cross: structured arm, thin rows beside it; strips.py) or "graded"
        (quality triangulation refined along the kirigami's edges; mesh.triangulate_pattern)
    h, edge : bulk edge length and length along the kirigami's edges [m]; for "graded",
        edge is None when it is not shorter than h (a uniform mesh)
    across, rows : elements across the arm's half width and the rows' depths [m] ("strips")
    sublayers : element layers through each kirigami layer
    substrate_sublayers : element layers through the substrate
    """

    kind: str
    h: float
    edge: float | None
    across: int
    rows: tuple
    sublayers: int
    substrate_sublayers: int


#: the built-in effects' names, in build order (a Scene reads the registry,
#: kiricalc.fe.effects.EFFECTS, as it is when it is made, so effects registered later count)
EFFECTS = tuple(_REGISTRY)
#: the built-in effects a scene simulates unless told otherwise: those with default=True
DEFAULT_EFFECTS = frozenset(name for name, e in _REGISTRY.items() if e.default)
#: small-strain Poisson ratio of every layer by default: close to the closed form's ½, yet
#: far enough from it that quadratic tetrahedra do not lock (K ≈ 20 μ)
DEFAULT_POISSON = 0.475
#: the patterns with a geometry of their own in the FE (fe.geometry: the cross's strips and
#: arm sides). Every other registered pattern (kiricalc.patterns.PATTERNS: the lotus, a
#: polygon, one added later) is meshed from its outlines: the sector between two mirror lines
#: where it has them (symmetry "D<k>"), else whole
BUILT_IN_FE_PATTERNS = ("cross", "full")


def _factorizations(err) -> int:
    """The tangent factorisations a failed attempt spent (0 where it built no model): a
    fallback's result counts them with its own."""
    built = getattr(err, "built", None)
    return 0 if built is None else int(built.problem.linear.factorizations)


def _farthest(attempts):
    """Of failed attempts, ``(name, FESolveError)`` in the order they ran, the error of the one
    whose last converged λ is the largest (the later on a tie), its reason naming where each
    other stopped; the attributes the driver put on it (targets reached, model, states) are
    kept, so its state is read on its own mesh."""
    from .solve import FESolveError

    best = max(range(len(attempts)), key=lambda i: (attempts[i][1].lam_converged, i))
    name, far = attempts[best]
    others = "; ".join(
        f"{other}: stopped at lam = {err.lam_converged:.6g}"
        for i, (other, err) in enumerate(attempts)
        if i != best
    )
    err = FESolveError(
        f"{far.reason} ({name}; {others})", far.lam_failed, far.lam_converged, far.state, far.path
    )
    for key, value in vars(far).items():
        vars(err).setdefault(key, value)
    return err


def is_outline_pattern(name) -> bool:
    """Whether the FE meshes the pattern ``name`` from its outlines (not a built-in geometry)."""
    return name not in BUILT_IN_FE_PATTERNS


#: the parts of the cross (or the full cover) a scene with the symmetry effect may simulate
SYMMETRY_MODELS = ("eighth", "quarter", "half")

#: how the path leaves the flat state: "auto" (bifurcation for a trilayer, imperfection else)
PATHS = ("auto", "bifurcation", "imperfection")


def _level(level) -> int:
    if isinstance(level, str):
        if level not in LEVEL_NAMES:
            raise ArgumentError(
                "level", f"must be one of {sorted(LEVEL_NAMES)} or {sorted(LEVELS)}; got {level!r}"
            )
        return LEVEL_NAMES[level]
    if level not in LEVELS:
        raise ArgumentError(
            "level", f"must be one of {sorted(LEVEL_NAMES)} or {sorted(LEVELS)}; got {level!r}"
        )
    return int(level)


@dataclass(frozen=True)
class MeshOptions:
    """How a scene is meshed.

    Parameters
    ----------
    level : int or str
        Mesh level 1-4 or "quick", "standard", "fine", "finest".
    mesh_size, edge_size, across, rows, sublayers : optional
        Override the level's :class:`MeshLevel` fields: target edge length and element
        length along the kirigami's edges (fractions of L), elements across the arm's half
        width, depths of the rows beside the arm (fractions of t_s), element layers through
        each kirigami layer (the substrate gets twice as many).
    substrate_sublayers : int, optional
        Element layers through the substrate (default: twice ``sublayers``). Any whole
        number on hexahedra; an even one on tetrahedra, whose split is mirrored about the
        substrate's mid-plane.
    mesh_kind : {"strips", "graded"}
        How the cross is meshed (:class:`MeshPlan`); other patterns are always "graded".
    element : {"hex", "tet"}
        Quadratic hexahedra (27 nodes; the default: the planar cells are cut into
        quadrilaterals, halving every length of the level) or quadratic tetrahedra (10
        nodes, on the planar mesh as it is). The levels of docs/accuracy.md are measured on
        hexahedra.
    symmetry_model : {"eighth", "quarter", "half"}
        The part of the cross or full cover simulated with the ``symmetry`` effect: between
        its mirror planes y = 0 and x = y, x = 0 and y = 0, or y = 0 alone (other patterns: the
        sector between two of their mirror lines). Without the effect the whole is simulated.
    """

    level: object = "quick"
    mesh_size: float | None = None
    edge_size: float | None = None
    sublayers: int | None = None
    substrate_sublayers: int | None = None
    across: int | None = None
    rows: tuple | None = None
    mesh_kind: str = "strips"
    element: str = "hex"
    symmetry_model: str = "eighth"

    def __post_init__(self):
        object.__setattr__(self, "level", _level(self.level))
        if self.mesh_size is not None and not 0 < self.mesh_size <= 0.5:
            raise ArgumentError(
                "mesh_size", f"must be in (0, 0.5] (a fraction of L); got {self.mesh_size!r}"
            )
        if self.edge_size is not None and not 0 < self.edge_size <= 0.5:
            raise ArgumentError(
                "edge_size", f"must be in (0, 0.5] (a fraction of L); got {self.edge_size!r}"
            )
        if self.sublayers is not None and not (int(self.sublayers) == self.sublayers >= 1):
            raise ArgumentError("sublayers", f"must be a whole number >= 1; got {self.sublayers!r}")
        if self.element not in ELEMENTS:
            raise ArgumentError("element", f"must be one of {ELEMENTS}; got {self.element!r}")
        if self.substrate_sublayers is not None:
            n = self.substrate_sublayers
            if not (int(n) == n >= 1):
                raise ArgumentError(
                    "substrate_sublayers", f"must be a whole number >= 1; got {n!r}"
                )
            if self.element == "tet" and int(n) % 2:
                raise ArgumentError(
                    "substrate_sublayers",
                    f"must be even with element='tet' (the "
                    f"tetrahedra split mirrored about the substrate's mid-plane); got {n!r}",
                )
        if self.across is not None and not (int(self.across) == self.across >= 1):
            raise ArgumentError("across", f"must be a whole number >= 1; got {self.across!r}")
        if self.rows is not None:
            rows = tuple(float(r) for r in self.rows)
            if any(not 0 < r < 1 for r in rows) or any(b <= a for a, b in zip(rows, rows[1:])):
                raise ArgumentError(
                    "rows",
                    f"must be increasing depths in (0, 1) (fractions of "
                    f"the substrate's thickness); got {self.rows!r}",
                )
            object.__setattr__(self, "rows", rows)
        if self.mesh_kind not in MESH_KINDS:
            raise ArgumentError("mesh_kind", f"must be one of {MESH_KINDS}; got {self.mesh_kind!r}")
        if self.symmetry_model not in SYMMETRY_MODELS:
            raise ArgumentError(
                "symmetry_model",
                f"must be one of {SYMMETRY_MODELS}; got {self.symmetry_model!r}",
            )


@dataclass(frozen=True)
class SolverOptions:
    """How a scene is solved.

    Parameters
    ----------
    path : {"auto", "bifurcation", "imperfection"}
        How the sheet leaves the flat state: along the flat branch to the threshold λ_c and
        onto the buckled branch by its critical mode (a trilayer: "auto" takes it), or by
        continuation from λ = 1 under the imperfection load (a bilayer; "auto" takes it).
    max_iter : int
        Newton iterations allowed per continuation step before the step is cut.
    min_step : float
        Smallest continuation step in λ (in √(λ − λ_c) on the buckled branch) before the solve
        gives up.
    imperfection : float
        Upward body load during a bilayer's continuation, as a fraction of μ_s·(t/L)³/L, t the
        stack's thickness [-]: about the load whose linear deflection is that fraction of t.
        Negative: downward, toward the negative state (:func:`kiricalc.fe.states`).
    solver : {"auto", "pardiso", "superlu"}, optional
        The sparse factorisation (:mod:`kiricalc.fe.linear`); default ``$KIRICALC_SOLVER``
        or "auto".
    """

    path: str = "auto"
    max_iter: int = 25
    min_step: float = 1e-3
    imperfection: float = 3.0
    solver: str | None = None

    def __post_init__(self):
        if self.path not in PATHS:
            raise ArgumentError("path", f"must be one of {PATHS}; got {self.path!r}")
        if self.solver is not None:
            from .linear import SOLVERS

            if self.solver not in SOLVERS:
                raise ArgumentError(
                    "solver", f"must be one of {list(SOLVERS)}; got {self.solver!r}"
                )
        if not np.isfinite(self.imperfection):
            raise ArgumentError(
                "imperfection", f"must be a finite number; got {self.imperfection!r}"
            )


@dataclass(frozen=True)
class MaterialOptions:
    """How the layers' material is modelled beyond their Mooney-Rivlin constants.

    Parameters
    ----------
    poisson : float
        Small-strain Poisson ratio of every layer (sets each bulk modulus).
    D1 : float, optional
        Abaqus' compressibility [1/Pa] for every layer (K = 2/D1); overrides ``poisson``.
    volumetric : {"point", "mean"}
        How the bulk term is integrated: at every quadrature point (the default) or at each
        tetrahedron's mean dilatation (for comparison only: softer, and its answers move
        erratically with the element layers).
    """

    poisson: float = DEFAULT_POISSON
    D1: float | None = None
    volumetric: str = "point"

    def __post_init__(self):
        if self.D1 is None and not -1.0 < self.poisson < 0.5:
            raise ArgumentError(
                "poisson", f"must be in (-1, 0.5) (0.5 would lock); got {self.poisson!r}"
            )
        if self.D1 is not None and not self.D1 > 0:
            raise ArgumentError("D1", f"must be > 0 1/Pa; got {self.D1!r}")
        if self.volumetric not in VOLUMETRIC:
            raise ArgumentError(
                "volumetric", f"must be one of {VOLUMETRIC}; got {self.volumetric!r}"
            )


@dataclass(frozen=True)
class WeightOptions:
    """How the ``gravity`` effect loads and holds the sheet (read only when it is on).

    Parameters
    ----------
    g : float
        Acceleration of free fall along −z [m/s²] (negative: the sheet held upside down).
    mount_radius : float, optional
        Radius of the mount under the centre that carries the weight [m] (the column of nodes
        within it, :mod:`kiricalc.fe.gravity`); default L/24, the cross's arm half-width at
        w/L = 1/12.
    """

    g: float = STANDARD_GRAVITY
    mount_radius: float | None = None

    def __post_init__(self):
        if not np.isfinite(self.g):
            raise ArgumentError("g", f"must be a finite acceleration in m/s^2; got {self.g!r}")
        if self.mount_radius is not None and not (
            np.isfinite(self.mount_radius) and self.mount_radius > 0
        ):
            raise ArgumentError("mount_radius", f"must be > 0 m; got {self.mount_radius!r}")

    def radius(self, L) -> float:
        """The mount's radius [m] for a design of size ``L`` [m] (L/24 unless given)."""
        return float(L) / 24.0 if self.mount_radius is None else float(self.mount_radius)


#: a scene's option groups: Scene field -> its class; their fields are also read (and given to
#: Scene.from_design and Scene.replace) by their own names, e.g. ``scene.level``
GROUPS = {
    "mesh": MeshOptions,
    "solving": SolverOptions,
    "material": MaterialOptions,
    "weight": WeightOptions,
}
_GROUP_OF = {f.name: g for g, cls in GROUPS.items() for f in dataclasses.fields(cls)}


def _sorted_options(options: dict, base=None) -> dict:
    """``options`` with the groups' own names gathered into their groups (merged into
    ``base``'s groups where given)."""
    out, parts = {}, {}
    for key, value in options.items():
        if key in _GROUP_OF:
            parts.setdefault(_GROUP_OF[key], {})[key] = value
        else:
            out[key] = value
    for group, values in parts.items():
        if group in out:
            raise ArgumentError(group, f"is given twice: as a group and as {sorted(values)}")
        current = getattr(base, group) if base is not None else GROUPS[group]()
        out[group] = dataclasses.replace(current, **values)
    return out


@dataclass(frozen=True)
class Scene:
    """A simulation request: what to simulate, and the mesh, solver and material options.

    Parameters
    ----------
    design : Design
        Materials, stack, L and n (its pre-stretch is the default of ``lams``).
    lams : tuple of float
        Pre-stretches to report, increasing, each >= 1.
    pattern : str
        A registered pattern (:data:`kiricalc.patterns.PATTERNS`): the paper's cross on its
        diamond substrate and the full cover have FE geometries of their own; any other (the
        lotus, a polygon) is meshed from its outlines, ``geometry``: with the ``symmetry``
        effect, the sector between two of its mirror lines (the lotus: a twentieth), else the
        whole. The fold check watches every kirigami edge over bare substrate
        (:mod:`kiricalc.fe.edges`); the contact effect is refused for such a pattern.
    geometry : kiricalc.patterns.Pattern, optional
        The outlines of such a pattern, scaled to the design's L (default: the registered
        pattern with its own defaults; a polygon's are required).
    w_over_L : float
        Arm width of the cross over L.
    effects : frozenset of str
        Which of the registered effects (:mod:`kiricalc.fe.effects`) to simulate.
    mesh : MeshOptions
        The mesh level and its overrides, the element, the symmetry model.
    solving : SolverOptions
        The path, Newton's budget, the imperfection load, the factorisation.
    material : MaterialOptions
        The compressibility and the bulk term's integration.
    weight : WeightOptions
        g and the mount's radius, for the ``gravity`` effect.

    Every option of the three groups is also an attribute of the scene by its own name
    (``scene.level``, ``scene.max_iter``, ``scene.poisson``), and :meth:`from_design` and
    :meth:`replace` take them by name.
    """

    design: Design
    lams: tuple = ()
    pattern: str = "cross"
    geometry: object = None
    w_over_L: float = 1.0 / 12.0
    effects: frozenset = DEFAULT_EFFECTS
    mesh: MeshOptions = MeshOptions()
    solving: SolverOptions = SolverOptions()
    material: MaterialOptions = MaterialOptions()
    weight: WeightOptions = WeightOptions()

    def __post_init__(self):
        if not isinstance(self.design, Design):
            raise ArgumentError("design", f"must be a kiricalc.Design; got {self.design!r}")
        if np.ndim(self.design.L) or np.ndim(self.design.eps) or np.ndim(self.design.n):
            raise ArgumentError("design", "must be a single design (scalar fields) for an FE check")
        for group, cls in GROUPS.items():
            if not isinstance(getattr(self, group), cls):
                raise ArgumentError(
                    group, f"must be a {cls.__name__}; got {getattr(self, group)!r}"
                )
        lams = self.lams if len(self.lams) else (float(self.design.lam),)
        lams = tuple(float(x) for x in np.atleast_1d(lams))
        if any(not np.isfinite(x) or x < 1 for x in lams):
            raise ArgumentError("lams", f"must hold pre-stretches >= 1; got {lams!r}")
        if any(b <= a for a, b in zip(lams, lams[1:])):
            raise ArgumentError("lams", f"must be strictly increasing; got {lams!r}")
        object.__setattr__(self, "lams", lams)
        effects = frozenset(self.effects)
        unknown = sorted(effects - set(_REGISTRY))  # the registry as it is now
        if unknown:
            raise ArgumentError("effects", f"must be drawn from {list(_REGISTRY)}; got {unknown}")
        object.__setattr__(self, "effects", effects)
        from ..patterns import PATTERNS
        from ..patterns import pattern as make_pattern

        if self.pattern not in PATTERNS:
            raise ArgumentError("pattern", f"must be one of {list(PATTERNS)}; got {self.pattern!r}")
        if is_outline_pattern(self.pattern):
            if self.geometry is None and self.pattern == "polygon":
                raise ArgumentError("geometry", "must hold the polygon's outlines; got None")
            if self.geometry is None:
                object.__setattr__(self, "geometry", make_pattern(self.pattern))
            if "contact" in effects:
                raise ArgumentError(
                    "effects",
                    f"cannot hold 'contact' for the {self.pattern} pattern yet: the fold check "
                    "watches its kirigami edges, but the contact penalty is proven on the "
                    "cross's arm sides only (leave the effect out; a fold through the kirigami "
                    "then makes the result untrusted)",
                )
        elif self.geometry is not None:
            raise ArgumentError(
                "geometry",
                f"is for the patterns meshed from their outlines, not {self.pattern!r}; got a "
                f"{type(self.geometry).__name__}",
            )
        if "gravity" in effects:
            d = self.design
            for role, m in (("substrate", d.substrate), ("kirigami", d.kirigami)):
                if m.density is None:
                    raise ArgumentError(
                        "effects",
                        f"can hold 'gravity' only when both materials have a density: the "
                        f"{role} {m.name!r} has none (give it one in a materials file); got "
                        f"{sorted(effects)}",
                    )
            r = self.weight.mount_radius
            if r is not None and not r < 0.5 * float(self.design.L):
                raise ArgumentError(
                    "mount_radius", f"must be < L/2 = {0.5 * float(self.design.L):g} m; got {r!r}"
                )
        if self.volumetric == "mean" and self.element != "tet":
            raise ArgumentError(
                "volumetric",
                "must be 'point' with element='hex' ('mean' is for tetrahedra); got 'mean'",
            )
        if self.path == "bifurcation" and not self.symmetric:
            raise ArgumentError(
                "path",
                "can be 'bifurcation' only for a trilayer (a stack "
                "symmetric about the substrate's mid-plane); got a bilayer",
            )

    def __getattr__(self, name):
        # the groups' options by their own names (called only where no attribute is found)
        group = _GROUP_OF.get(name)
        if group is None:
            raise AttributeError(f"'Scene' object has no attribute {name!r}")
        return getattr(object.__getattribute__(self, group), name)

    @staticmethod
    def option_names() -> list[str]:
        """Every option a scene takes by name: its own fields and its groups' (sorted)."""
        own = {f.name for f in dataclasses.fields(Scene)} - set(GROUPS)
        return sorted(own | set(_GROUP_OF))

    @property
    def symmetric(self) -> bool:
        """Whether the stack is mirror-symmetric about the substrate's mid-plane (a trilayer)."""
        return self.design.stack == "trilayer"

    @property
    def branch(self) -> str:
        """The path that runs: "bifurcation" or "imperfection" (``path`` resolved)."""
        if self.path != "auto":
            return self.path
        return "bifurcation" if self.symmetric and "prestretch" in self.effects else "imperfection"

    @classmethod
    def from_design(cls, design: Design, **options) -> "Scene":
        """The scene that checks ``design``: thinning iff the design uses it, all else on.
        ``options`` are the scene's fields or any of its groups' options by name.

        Examples
        --------
        >>> from kiricalc import Design, preset
        >>> s = Scene.from_design(Design(preset("substrate"), preset("kg"), lam=1.6), level=2)
        >>> s.lams, s.level, s.mesh.level, sorted(s.effects)
        ((1.6,), 2, 2, ['contact', 'imperfection', 'prestretch', 'symmetry'])
        """
        effects = {name for name, e in _REGISTRY.items() if e.default}
        if not design.thinning:
            effects.discard("thinning")
        if is_outline_pattern(options.get("pattern", "cross")):
            # the contact penalty is the cross's (see __post_init__); the fold check is not
            effects -= {"contact"}
        options.setdefault("effects", frozenset(effects))
        return cls(design, **_sorted_options(options))

    def without(self, *effects) -> "Scene":
        return dataclasses.replace(self, effects=self.effects - set(effects))

    def replace(self, **changes) -> "Scene":
        """A copy with ``changes``: fields, or the groups' options by name."""
        return dataclasses.replace(self, **_sorted_options(changes, base=self))

    def mesh_plan(self) -> MeshPlan:
        """The mesh this scene asks for, in metres: its level with the overrides applied.

        Examples
        --------
        >>> from kiricalc import Design, preset
        >>> d = Design(preset("substrate"), preset("kg"), L=0.048, lam=1.6)
        >>> p = Scene.from_design(d, level=2).mesh_plan()
        >>> rows = [round(r, 6) for r in p.rows]
        >>> p.kind, round(p.h, 6), round(p.edge, 6), p.across, rows, p.sublayers
        ('strips', 0.004, 0.004, 1, [0.000198, 0.000319], 1)
        >>> p.substrate_sublayers, Scene.from_design(d, level=4).mesh_plan().substrate_sublayers
        (2, 4)
        """
        level = LEVELS[self.level]
        pick = lambda override, default: default if override is None else override  # noqa: E731
        L = float(self.design.L)
        h = pick(self.mesh_size, level.h) * L
        edge = pick(self.edge_size, level.edge) * L
        t_s = float(self.design.substrate.thickness)
        rows = tuple(r * t_s for r in pick(self.rows, level.rows))
        kind = self.mesh_kind if self.pattern == "cross" else "graded"
        if kind == "graded" and edge >= h:
            edge = None
        sublayers = int(pick(self.sublayers, level.sublayers))
        if self.substrate_sublayers is not None:
            substrate = int(self.substrate_sublayers)
        elif self.sublayers is not None or level.substrate is None:
            substrate = 2 * sublayers
        elif self.level == 1 and self._narrow_strip():
            substrate = OUTLINE_QUICK_SUBSTRATE
        else:
            substrate = level.substrate
        if self.element == "tet":
            substrate += substrate % 2
        return MeshPlan(
            kind, h, edge, int(pick(self.across, level.across)), rows, sublayers, substrate
        )

    def run(self, progress=None):
        """Mesh, assemble the requested terms, solve, report: an :class:`FEResult`.

        Two fallbacks follow a failed solve, each said first in ``solves`` and named by
        ``fallback``. Where the buckled branch fails (``path`` "auto" on a trilayer: past λ_c
        the branch may fold, e.g. where a flap of bare substrate curls, and its follower may
        not find the far side), the scene is solved again on the same mesh along the
        imperfection path, which reaches the target by another route; the result keeps the
        flat branch's λ_c (``lam_c``, ``threshold``) and its ``branch`` reads "imperfection".
        The quick level's single element layer through the substrate cannot crease gradually
        at the arm's edge; at large pre-stretch it snaps there. When the quick level (with no
        through-thickness override) still fails, the scene is solved again with two substrate
        layers (``mesh``). A fallback's ``factorizations`` include the failed attempts'. If
        every attempt fails, the error is that of the attempt that got farther along the path
        (its last converged state is the better start), its reason naming where the others
        stopped.
        """
        from .driver import run_scene
        from .solve import FESolveError

        layer = ", one substrate layer" if self._quick_retry() else ""
        path = "buckled branch" if self.branch == "bifurcation" else "imperfection path"
        attempts = []

        def fell_back(result, fallback, note):
            # the result says first how it came about, and counts the failed attempts' work
            result.solves.insert(0, note)
            result.fallback = fallback
            result.factorizations += sum(_factorizations(err) for _, err in attempts)
            return result

        try:
            return run_scene(self, progress=progress)
        except FESolveError as err:
            attempts.append((path + layer, err))
        if self.path == "auto" and self.branch == "bifurcation":
            try:
                result = run_scene(self.replace(path="imperfection"), progress=progress)
            except FESolveError as err:
                attempts.append(("imperfection path" + layer, err))
            else:
                first = attempts[0][1]
                result.lam_c, result.threshold = first.lam_c, first.threshold
                return fell_back(
                    result,
                    "imperfection path",
                    f"the buckled branch failed ({first}); solved again along the imperfection "
                    "path on the same mesh",
                )
        if not self._quick_retry():
            raise _farthest(attempts) if len(attempts) > 1 else attempts[0][1]
        try:
            result = run_scene(self.replace(substrate_sublayers=2), progress=progress)
        except FESolveError as err:
            attempts.append(("two substrate layers", err))
            raise _farthest(attempts) from None
        tried = "; ".join(f"{name}: {err}" for name, err in attempts)
        return fell_back(
            result,
            "two substrate layers",
            f"quick level with one substrate layer failed ({tried}); solved again with two "
            "substrate layers",
        )

    def _narrow_strip(self) -> bool:
        """Whether the outline pattern has a strip narrower than NARROW substrate thicknesses
        (at the design's size)."""
        if self.geometry is None or not is_outline_pattern(self.pattern):
            return False
        gap = self.geometry.narrowest_gap() * float(self.design.L) / float(self.geometry.L)
        return gap < NARROW * float(self.design.substrate.thickness)

    def _quick_retry(self) -> bool:
        """Whether a failed solve is tried again with two substrate layers (the quick level
        with no through-thickness override, on one substrate layer)."""
        return (
            self.level == 1
            and self.substrate_sublayers is None
            and self.sublayers is None
            and self.mesh_plan().substrate_sublayers < 2
        )
