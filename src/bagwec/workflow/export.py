"""``bagwec export-fmu``: the FMU of an assembled case.

`export_case` exports `CaseAssembly.nonlinear` (the model with its own excitation table)
with `bagwec.fmu.export.export_fmu`, named by the case
(`bagwec.fmu.description.model_identifier_for`).
"""

from __future__ import annotations

from bagwec.config.paths import writable_file
from bagwec.fmu.export import ExportResult, export_fmu, model_identifier_for
from bagwec.workflow.case import CaseAssembly

__all__ = ["export_case"]


def export_case(case: CaseAssembly, path, *, fmi_version: int = 2,
                optimisation: str = "-O2", option: str = "path") -> ExportResult:
    """Export a case's nonlinear model as an FMU (FMI 2.0 or 3.0, ME + CS) at ``path``.

    ``path`` is checked first (`bagwec.config.paths.writable_file`; ``option`` names it in
    the message, e.g. ``"-o"``), before the model is built and compiled.
    """
    if not isinstance(case, CaseAssembly):
        raise ValueError(f"case: {type(case).__name__}: must be a CaseAssembly "
                         "(bagwec.workflow.case.assemble)")
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}: must be 2 or 3")
    writable_file(path, option)
    return export_fmu(case.nonlinear, path, fmi_version=fmi_version, optimisation=optimisation,
                      model_identifier=model_identifier_for(case.name))
