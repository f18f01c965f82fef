"""The sampled PTO controller as its own FMU (FMI 2.0 Co-Simulation, C, issue 16).

`export_controller_fmu` writes an FMU whose one C file is the hand-written
``bagwec/fmu/c/controller/bagwec_controller.c`` (the law, the FMI 2.0 front-end) preceded by
a generated block of ``#define`` (the GUID and the start values, the same as the
``modelDescription.xml``'s), compiled like the WEC FMU (`bagwec.fmu.export.compile_binaries`:
gcc for linux64, mingw-w64 for win64).

The law (the same as `bagwec.timedomain.control.Controller`), in the units of the WEC FMU's
input ``pto_control`` = g / pto_conductance: sample k at t_k = k dt measures
dp_k = p1(t_k) - p2(t_k); u over [t_k, t_k+1) is u_k, u_0 = on_control; with the state mode
(0 normal, 1 special), n (samples left in special mode) and s (sign of dp at the last
normal-mode sample, initially 0), at sample k::

    mode 0: if N_hold > 0 and s != 0 and dp_k != 0 and sign(dp_k) != s: mode = 1, n = N_hold
            if dp_k != 0: s = sign(dp_k)
    mode 1: n = n - 1; if n == 0: mode = 0, s = sign(dp_k)
    u_k+1 = special_control if mode == 1 else on_control,  N_hold = floor(hold_time / dt + 0.5)

Variables (`VARIABLES`): inputs ``p1``, ``p2`` [Pa]; output ``pto_control`` [1] (no direct
feedthrough: the doStep from t_k computes u_k+1 from the inputs at t_k); fixed parameters
``on_control`` [1], ``special_control`` [1] (0 latching, g_max / pto_conductance
declutching), ``hold_time`` [s] (0: constant), ``sample_interval`` [s] (every doStep must be
exactly one sample).
"""

from __future__ import annotations

import datetime
import hashlib
import math
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from bagwec.fmu.export import PLATFORMS, compile_binaries, fmu_source_dir, platform_compiler

__all__ = ["ControllerVariable", "VARIABLES", "CONTROLLER_SOURCE", "ControllerExport",
           "controller_source_dir", "controller_description", "export_controller_fmu",
           "DEFAULT_CONTROLLER_IDENTIFIER", "check_controller_parameters"]

#: The model identifier (binary name) of the controller FMU.
DEFAULT_CONTROLLER_IDENTIFIER = "bagwec_controller"
#: The hand-written C file (in ``bagwec/fmu/c/controller``).
CONTROLLER_SOURCE = "bagwec_controller.c"


@dataclass(frozen=True)
class ControllerVariable:
    """One variable of the controller FMU (the C's value references and ranges)."""

    name: str
    vr: int
    causality: str
    variability: str
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    min_exclusive: bool = False  # the C refuses the minimum itself (on_control > 0)


#: In XML order; value references, ranges and units are those of bagwec_controller.c.
VARIABLES = (
    ControllerVariable("p1", 0, "input", "continuous", "Pa",
                       "dynamic gauge pressure of chamber 1 (WEC FMU output p1), sampled at "
                       "the communication points", -1e9, 1e9),
    ControllerVariable("p2", 1, "input", "continuous", "Pa",
                       "dynamic gauge pressure of chamber 2 (WEC FMU output p2), sampled at "
                       "the communication points", -1e9, 1e9),
    ControllerVariable("pto_control", 2, "output", "discrete", "1",
                       "PTO conductance factor for the WEC FMU input pto_control, held over "
                       "each sample interval (computed from the previous sample)"),
    ControllerVariable("on_control", 10, "parameter", "fixed", "1",
                       "pto_control in normal mode (g_on / pto_conductance), > 0", 0.0, 1e6,
                       min_exclusive=True),
    ControllerVariable("special_control", 11, "parameter", "fixed", "1",
                       "pto_control in special mode: 0 latching (valve shut), g_max / "
                       "pto_conductance declutching", 0.0, 1e6),
    ControllerVariable("hold_time", 12, "parameter", "fixed", "s",
                       "time in special mode after a reversal of p1 - p2 (0: constant "
                       "conductance, never special); N_hold = floor(hold_time / "
                       "sample_interval + 0.5) samples", 0.0, 1e5),
    ControllerVariable("sample_interval", 13, "parameter", "fixed", "s",
                       "sample interval of the controller: every doStep must be exactly one "
                       "(the co-simulation communication step)", 1e-6, 1e3),
)
_BY_NAME = {v.name: v for v in VARIABLES}
_DESCRIPTION = ("bagwec sampled PTO controller (latching, declutching, constant): pto_control "
                "from the sign of p1 - p2, one sample delay")
_PARAMETERS = ("on_control", "special_control", "hold_time", "sample_interval")


@dataclass(frozen=True)
class ControllerExport:
    """What `export_controller_fmu` built."""

    path: Path
    guid: str
    model_identifier: str
    compile_time_s: float
    fmu_bytes: int
    platforms: tuple
    start_values: dict


def controller_source_dir() -> Path:
    """``bagwec/fmu/c/controller`` (package data)."""
    folder = fmu_source_dir() / "controller"
    if not (folder / CONTROLLER_SOURCE).is_file():
        raise FileNotFoundError(f"controller FMU source {CONTROLLER_SOURCE} not found in "
                                f"{folder}")
    return folder


def check_controller_parameters(**values) -> dict:
    """The start values ``on_control``, ``special_control``, ``hold_time``,
    ``sample_interval`` as floats, each within the range the FMU accepts (`VARIABLES`);
    ValueError naming the parameter, the value and the range otherwise."""
    out = {}
    for name in _PARAMETERS:
        if name not in values:
            raise ValueError(f"{name}: missing (a controller FMU parameter)")
        v = _BY_NAME[name]
        value = values[name]
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} = {value!r}: must be a number in {_range(v)}") from None
        low_ok = value > v.minimum if v.min_exclusive else value >= v.minimum
        if not (math.isfinite(value) and low_ok and value <= v.maximum):
            raise ValueError(f"{name} = {value!r}: must be in {_range(v)}"
                             f"{' [' + v.unit + ']' if v.unit != '1' else ''}")
        out[name] = value
    unknown = set(values) - set(_PARAMETERS)
    if unknown:
        raise ValueError(f"unknown controller parameter(s) {sorted(unknown)}: the FMU has "
                         f"{', '.join(_PARAMETERS)}")
    n_hold = math.floor(out["hold_time"] / out["sample_interval"] + 0.5)
    if n_hold > 1e12:
        raise ValueError(f"hold_time / sample_interval = {n_hold:g}: must be at most 1e12 "
                         "samples")
    return out


def _range(v: ControllerVariable) -> str:
    return f"{'(' if v.min_exclusive else '['}{v.minimum:g}, {v.maximum:g}]"


def _fmt(x: float) -> str:
    return repr(float(x))


def controller_description(start: dict, *, model_identifier: str, guid: str,
                           version: str) -> str:
    """The FMI 2.0 ``modelDescription.xml`` (Co-Simulation only) with the start values
    ``start`` of the parameters (`check_controller_parameters`)."""
    index = {v.name: i + 1 for i, v in enumerate(VARIABLES)}
    rows = []
    for v in VARIABLES:
        attrs = [f"name={quoteattr(v.name)}", f'valueReference="{v.vr}"',
                 f"description={quoteattr(v.description)}", f'causality="{v.causality}"',
                 f'variability="{v.variability}"']
        inner = [f'unit="{v.unit}"']
        if v.minimum is not None:
            inner += [f'min="{_fmt(v.minimum)}"', f'max="{_fmt(v.maximum)}"']
        if v.causality == "parameter":
            attrs.append('initial="exact"')
            inner.append(f'start="{_fmt(start[v.name])}"')
        elif v.causality == "input":
            inner.append('start="0.0"')
        rows.append(f'    <ScalarVariable {" ".join(attrs)}>\n'
                    f'      <Real {" ".join(inner)}/>\n    </ScalarVariable>')
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    out = index["pto_control"]
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(model_identifier)}
  guid="{guid}" description={quoteattr(_DESCRIPTION)}
  generationTool="bagwec {version}" generationDateAndTime="{now}"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="false"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canInterpolateInputs="false"
    maxOutputDerivativeOrder="0" providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="{CONTROLLER_SOURCE}"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning"
      description="warnings (a non-finite input before the end of initialisation)"/>
    <Category name="logStatusError" description="errors (invalid arguments or calls)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stepSize="{_fmt(start['sample_interval'])}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="{out}" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="{out}" dependencies="{index['on_control']}"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def _c_source(start: dict, guid: str) -> str:
    """The FMU's one C file: the generated #defines, then the hand-written text."""
    body = (controller_source_dir() / CONTROLLER_SOURCE).read_text()
    head = ["/* Generated by bagwec.fmu.controller: GUID and start values (the same as the",
            " * modelDescription.xml's); the hand-written controller follows. */",
            f'#define BWC_GUID "{guid}"',
            *(f"#define BWC_{name.upper()} {_fmt(start[name])}" for name in _PARAMETERS), ""]
    return "\n".join(head) + body


def export_controller_fmu(path, *, on_control: float, special_control: float,
                          hold_time: float, sample_interval: float,
                          platforms=("linux64",),
                          model_identifier: str = DEFAULT_CONTROLLER_IDENTIFIER,
                          optimisation: str = "-O2") -> ControllerExport:
    """Write the controller FMU (FMI 2.0 Co-Simulation) at ``path``.

    Parameters
    ----------
    path : path
        The .fmu written.
    on_control, special_control : float
        pto_control in normal and in special mode [1] (relative to the WEC FMU's
        pto_conductance): latching special_control = 0, declutching g_max / g_nom.
    hold_time : float
        Time in special mode [s] (0: constant).
    sample_interval : float
        Sample interval = communication step [s].
    platforms : sequence of str
        "linux64" (gcc) and/or "win64" (mingw-w64), as `bagwec.fmu.export.export_fmu`.
    model_identifier : str
        C identifier: the binary's name.
    optimisation : str
        Compiler optimisation flag.
    """
    from bagwec import __version__

    start = check_controller_parameters(on_control=on_control,
                                        special_control=special_control,
                                        hold_time=hold_time, sample_interval=sample_interval)
    if not model_identifier.isidentifier():
        raise ValueError(f"model_identifier = {model_identifier!r}: must be a C identifier")
    platforms = tuple(dict.fromkeys(platforms))
    if not platforms:
        raise ValueError("platforms: at least one (linux64, win64)")
    for p in platforms:
        if p not in PLATFORMS:
            raise ValueError(f"platforms: {p!r} is not one of {', '.join(PLATFORMS)}")
    compilers = {p: platform_compiler(p) for p in platforms}
    path = Path(path)
    digest = hashlib.sha256(_c_source(start, "{GUID}").encode())
    digest.update(model_identifier.encode())
    guid = "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"
    with tempfile.TemporaryDirectory(prefix="bagwec_ctrl_") as tmp:
        tmp = Path(tmp)
        src = tmp / "sources"
        src.mkdir()
        (src / CONTROLLER_SOURCE).write_text(_c_source(start, guid))
        (tmp / "modelDescription.xml").write_text(
            controller_description(start, model_identifier=model_identifier, guid=guid,
                                   version=__version__))
        binaries = {f"binaries/{PLATFORMS[p].folder[2]}/{model_identifier}"
                    f"{PLATFORMS[p].suffix}": p for p in platforms}
        seconds = compile_binaries(src, tmp, binaries, compilers, optimisation=optimisation)
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(tmp / "modelDescription.xml", "modelDescription.xml")
            for name in binaries:
                zf.write(tmp / name, name)
            zf.write(src / CONTROLLER_SOURCE, f"sources/{CONTROLLER_SOURCE}")
    return ControllerExport(path=path, guid=guid, model_identifier=model_identifier,
                            compile_time_s=seconds, fmu_bytes=path.stat().st_size,
                            platforms=platforms, start_values=start)
