"""``bagwec export-fmu``: the FMU of an assembled case.

`export_case` exports `CaseAssembly.nonlinear` (the model with its own excitation table)
with `bagwec.fmu.export.export_fmu`, named by the case
(`bagwec.fmu.description.model_identifier_for`).

A statically unstable mean equilibrium (the check of ``bagwec rao``:
`static_stiffness`, the smallest quasi-static stiffness with the PTO open, < 0, e.g. far too
much air in the tanks on the middle section of the S) is refused: the FMU's model would
leave its mean state at the first disturbance. ``force=True`` (``--force``) exports it
anyway with an `UnstableEquilibriumWarning`.
"""

from __future__ import annotations

import warnings

from bagwec.config.paths import writable_file
from bagwec.fmu.export import ExportResult, export_fmu, model_identifier_for
from bagwec.workflow.case import CaseAssembly

__all__ = ["export_case", "static_stiffness", "stability_problem", "UnstableEquilibriumError",
           "UnstableEquilibriumWarning"]


class UnstableEquilibriumError(RuntimeError):
    """The case's mean equilibrium is statically unstable: no FMU without ``force``."""


class UnstableEquilibriumWarning(UserWarning):
    """An FMU of a statically unstable mean equilibrium was exported (``force``)."""


def static_stiffness(case: CaseAssembly) -> float | None:
    """Smallest quasi-static stiffness of the case's mean equilibrium, PTO open [N/m].

    The value ``bagwec rao`` checks (``static_stiffness_min`` of
    `bagwec.frequency.response.response_dataset`: `static_stability` of the linear model,
    no BEM needed); None for a deflated bag (no air, no nonlinear model).
    """
    from bagwec.frequency.linear import linear_model
    from bagwec.frequency.response import static_stability

    if not case.case.inflated:
        return None
    return static_stability(linear_model(case.equilibrium, case.case))["pto_open"]


def stability_problem(case: CaseAssembly) -> str | None:
    """Why the case's mean equilibrium is statically unstable (one line), else None."""
    stiffness = static_stiffness(case)
    if stiffness is None or stiffness >= 0:
        return None
    c, air = case.case, case.device.air
    return (f"{case.scenario.path}: case {case.name}: the mean equilibrium is statically "
            f"unstable (smallest quasi-static stiffness {stiffness:.3g} N/m < 0 with the PTO "
            f"open, the check of bagwec rao; tanks {c.tanks_v1}+{c.tanks_v2} of "
            f"{air.tank_volume * 1e3:g} L, bag volume {c.bag_volume * 1e3:g} L on the "
            f"{case.equilibrium.branch} section): the model leaves its mean state at the "
            "first disturbance")


def export_case(case: CaseAssembly, path, *, fmi_version: int = 2,
                optimisation: str = "-O2", force: bool = False,
                platforms=("linux64",), option: str = "path") -> ExportResult:
    """Export a case's nonlinear model as an FMU (FMI 2.0 or 3.0, ME + CS) at ``path``.

    ``path`` is checked first (`bagwec.config.paths.writable_file`; ``option`` names it in
    the message, e.g. ``"-o"``), before the model is built and compiled.

    Parameters
    ----------
    case : CaseAssembly
    path : path
        FMU file to write.
    fmi_version : {2, 3}
    optimisation : str
        gcc optimisation level.
    force : bool
        Export a statically unstable mean equilibrium too (with an
        `UnstableEquilibriumWarning`).
    platforms : tuple of str
        Binaries to build: "linux64", "win64" (`bagwec.fmu.export.PLATFORMS`; win64 with
        mingw-w64).
    option : str
        The name of ``path`` in error messages.

    Raises
    ------
    UnstableEquilibriumError
        If the mean equilibrium is statically unstable (`stability_problem`) and not
        ``force``; checked before anything is built.
    """
    if not isinstance(case, CaseAssembly):
        raise ValueError(f"case: {type(case).__name__}: must be a CaseAssembly "
                         "(bagwec.workflow.case.assemble)")
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}: must be 2 or 3")
    writable_file(path, option)
    problem = stability_problem(case)
    if problem is not None:
        if not force:
            raise UnstableEquilibriumError(f"{problem}; no FMU written (--force, or "
                                           "force=True, exports it anyway)")
        warnings.warn(f"{problem}; exported anyway (force)", UnstableEquilibriumWarning,
                      stacklevel=2)
    return export_fmu(case.nonlinear, path, fmi_version=fmi_version, optimisation=optimisation,
                      model_identifier=model_identifier_for(case.name), platforms=platforms)
