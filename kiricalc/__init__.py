"""kiricalc: design calculator for bistable kirigami laminates.

Closed-form model of Mungekar et al. (pre-stretched substrate bonded to one
or two kirigami layers): Mooney-Rivlin energy and stress, laminate bending
stiffness, the energy-balance curvature, pyramid and cap height laws, the
bilayer → trilayer rescaling and inverse design, and the trilayer's buckling threshold.
SI units throughout.

Importing kiricalc loads numpy only; scipy, sympy and scikit-fem are imported
by the modules that need them (:mod:`kiricalc.symbolic`, :mod:`kiricalc.fe`).
"""

from .balance import curvature, curvature_from_energy, mismatch_strain
from .design import (
    Design,
    Prediction,
    Rescale,
    Solution,
    prestretch_for_height,
    rescale_to_trilayer,
    size_for_height,
)
from .flap import arm_stretch, flap_slack_height, flap_slack_height_of
from .laminate import (
    bending_stiffness_bilayer,
    bending_stiffness_trilayer,
    laminate_stiffness,
    membrane_stiffness,
    neutral_axis,
    stiffness_ratio_sqrt,
    trilayer_excess_stiffness,
)
from .materials import Material, mr_energy, mr_modulus, mr_stress, preset, presets, read_materials
from .patterns import area_fraction, cross_area_fraction
from .shapes import curvature_length, curvature_length_for_height, height_deficit, height_ratio
from .threshold import critical_mismatch, threshold_estimate
from .validity import validity


def _version() -> str:
    """The version of pyproject.toml: the installed distribution's, else (a source tree on the
    path, not installed) read from the pyproject.toml beside the package."""
    from importlib import metadata

    try:
        return metadata.version("kiricalc")
    except metadata.PackageNotFoundError:
        import os
        import re

        here = os.path.join(os.path.dirname(os.path.dirname(__file__)), "pyproject.toml")
        try:
            with open(here) as f:
                found = re.search(r'^version\s*=\s*"([^"]+)"', f.read(), re.M)
        except OSError:
            found = None
        return found.group(1) if found else "0+unknown"


__version__ = _version()

__all__ = [
    "Design",
    "Material",
    "Prediction",
    "Rescale",
    "Solution",
    "area_fraction",
    "bending_stiffness_bilayer",
    "bending_stiffness_trilayer",
    "cross_area_fraction",
    "curvature",
    "curvature_from_energy",
    "curvature_length",
    "curvature_length_for_height",
    "height_deficit",
    "height_ratio",
    "laminate_stiffness",
    "membrane_stiffness",
    "mismatch_strain",
    "mr_energy",
    "mr_modulus",
    "mr_stress",
    "neutral_axis",
    "preset",
    "presets",
    "prestretch_for_height",
    "read_materials",
    "validity",
    "rescale_to_trilayer",
    "size_for_height",
    "stiffness_ratio_sqrt",
    "trilayer_excess_stiffness",
    "critical_mismatch",
    "threshold_estimate",
    "arm_stretch",
    "flap_slack_height",
    "flap_slack_height_of",
]
