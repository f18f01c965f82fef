"""Variables, value references and ``modelDescription.xml`` of the bagwec FMU (FMI 2.0, 3.0).

One variable list (`fmu_variables`, built from the parameter and input table of
`bagwec.fmu.parameters` and `OUTPUTS`) drives the XML of both versions; the same `VR`
gives the C value-reference macros of ``model_data.h``, and `bagwec.fmu.parameters.c_header`
the C ranges, so the XML and the C cannot disagree (tests/fmu/test_export.py checks the
variable list of the FMU's README.md against the table). The model identifier:
`model_identifier_for`.

Value-reference layout (Real unless noted)::

    0            time (readable with fmi2GetReal, not listed: see `fmu_variables`)
    1 .. 10      real parameters (REAL_PARAMETERS order)
    20, 21       wave_mode, seed (Integer parameters)
    100 .. 110   outputs (OUTPUTS order: eta first)
    200          input pto_control
    201 ..       inputs excitation_<basis mode> (2N of them)
    1000 + i     state i (local), 2000 + i its derivative
    3000 + j     FMI 3.0 only: limit_<name>, validity limit j (local; its event indicator)
"""

from __future__ import annotations

import datetime
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

from bagwec.fmu.parameters import (
    EXCITATION_INPUT,
    INTEGER_PARAMETERS,
    PTO_CONTROL,
    REAL_PARAMETERS,
    case_parameters,
)

__all__ = ["REAL_PARAMETERS", "INTEGER_PARAMETERS", "OUTPUTS", "UNITS", "FmuVariable",
           "fmu_variables", "model_description", "model_description_fmi3",
           "build_description_fmi3", "VR", "DEFAULT_MODEL_IDENTIFIER", "model_identifier_for"]

#: Model identifier (C identifier, name of the binary) of an FMU exported without a case name.
DEFAULT_MODEL_IDENTIFIER = "bagwec"


def model_identifier_for(case_name: str) -> str:
    """The model identifier of a case's FMU: ``bagwec_<name>``, every character of the case
    name that is not a letter or digit replaced by ``_`` (e.g. "M" -> "bagwec_M")."""
    return DEFAULT_MODEL_IDENTIFIER + "_" + "".join(ch if ch.isalnum() else "_"
                                                    for ch in case_name)


#: Value-reference bases (see the module docstring).
VR = {"time": 0, "par0": 1, "wave_mode": 20, "seed": 21, "out0": 100, "pto_control": 200,
      "exc0": 201, "x0": 1000, "dx0": 2000, "lim0": 3000}

#: (name, unit, description): eta then the bagwec simulate time-series names.
OUTPUTS = (
    ("eta", "m", "incident wave elevation at the device axis (0 in wave_mode 2)"),
    ("z_float", "m", "float heave displacement from equilibrium"),
    ("z_cylinder", "m", "cylinder heave displacement from equilibrium"),
    ("z_top", "m", "displacement of the top of the bag (node 1) from equilibrium"),
    ("z_bottom", "m", "displacement of the bottom of the bag (node N+1) from equilibrium"),
    ("bag_volume", "m3", "bag volume (closed by the end discs)"),
    ("p1", "Pa", "dynamic gauge pressure in chamber 1 (bag, pipe, V1 tanks), minus the mean"),
    ("p2", "Pa", "dynamic gauge pressure in chamber 2 (V2 tanks), minus the mean"),
    ("mass_flow", "kg/s", "air mass flow through the PTO from V1 to V2"),
    ("pto_power", "W", "PTO power (pressure drop times volume flow)"),
    ("tension", "N", "tension of the top tendon element, sum over tendons"),
)
#: unit -> SI base-unit exponents (kg, m, s)
UNITS = {"m": (0, 1, 0), "s": (0, 0, 1), "m3": (0, 3, 0), "Pa": (1, -1, -2),
         "kg/s": (1, 0, -1), "W": (1, 2, -3), "N": (1, 1, -2), "m3/(s.Pa)": (-1, 4, 1),
         "1": (0, 0, 0)}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of the FMU."""

    name: str
    vr: int
    kind: str  # "Real" or "Integer"
    causality: str
    variability: str
    unit: str | None
    description: str
    start: float | int | None = None
    initial: str | None = None
    derivative_of: int | None = None  # 1-based index of the state
    minimum: float | None = None
    maximum: float | None = None


def fmu_variables(basis_names, n_states: int, pto_conductance: float,
                  state_descriptions=None, *, omega_range,
                  length_scale: float = 1.0) -> list[FmuVariable]:
    """The variable list in XML order (parameters, inputs, outputs, states, derivatives).

    Parameters
    ----------
    basis_names : sequence of str
        The 2N BEM basis-mode names (inputs ``excitation_<name>``).
    n_states : int
        Continuous states of the model.
    pto_conductance : float
        Default PTO conductance of the case [m3/(s Pa)].
    state_descriptions : sequence of str, optional
        One description per state.
    omega_range : (float, float)
        Frequencies of the excitation table [rad/s] (ranges of the periods:
        `bagwec.fmu.parameters.case_parameters`).
    length_scale : float
        Froude length scale of the device (1: the tank model), for the defaults.
    """
    # no "time" variable: optional in FMI 2, and FMI Library (libcosim) rejects one without
    # a start value, which the standard forbids for the independent variable
    out = []
    for i, p in enumerate(case_parameters(pto_conductance, omega_range,
                                          length_scale=length_scale)):
        start = p.default
        out.append(FmuVariable(p.name, VR["par0"] + i, "Real", p.causality, p.variability,
                               p.unit, p.description, start=float(start), initial="exact",
                               minimum=float(p.minimum), maximum=float(p.maximum)))
    for p in INTEGER_PARAMETERS:
        out.append(FmuVariable(p.name, VR[p.name], "Integer", p.causality, p.variability,
                               p.unit, p.description, start=int(p.default), initial="exact",
                               minimum=int(p.minimum), maximum=int(p.maximum)))
    c = PTO_CONTROL
    out.append(FmuVariable(c.name, VR["pto_control"], "Real", c.causality, c.variability,
                           c.unit, c.description, start=float(c.default),
                           minimum=float(c.minimum), maximum=float(c.maximum)))
    e = EXCITATION_INPUT
    for b, name in enumerate(basis_names):
        out.append(FmuVariable(e.name.format(mode=name), VR["exc0"] + b, "Real", e.causality,
                               e.variability, e.unit, e.description.format(mode=name),
                               start=float(e.default), minimum=float(e.minimum),
                               maximum=float(e.maximum)))
    for i, (name, unit, desc) in enumerate(OUTPUTS):
        out.append(FmuVariable(name, VR["out0"] + i, "Real", "output", "continuous", unit, desc))
    first_state = len(out) + 1
    for i in range(n_states):
        desc = state_descriptions[i] if state_descriptions else f"scaled model state {i}"
        out.append(FmuVariable(f"state_{i:02d}", VR["x0"] + i, "Real", "local", "continuous",
                               None, desc, start=0.0, initial="exact"))
    for i in range(n_states):
        out.append(FmuVariable(f"der(state_{i:02d})", VR["dx0"] + i, "Real", "local",
                               "continuous", None, f"time derivative of state_{i:02d}",
                               derivative_of=first_state + i))
    return out


def _fmt(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _variable_xml(v: FmuVariable) -> str:
    attrs = [f"name={quoteattr(v.name)}", f'valueReference="{v.vr}"',
             f"description={quoteattr(v.description)}", f'causality="{v.causality}"',
             f'variability="{v.variability}"']
    if v.initial is not None:
        attrs.append(f'initial="{v.initial}"')
    inner = []
    if v.unit is not None:
        inner.append(f'unit="{v.unit}"')
    if v.derivative_of is not None:
        inner.append(f'derivative="{v.derivative_of}"')
    if v.minimum is not None:
        inner.append(f'min="{_fmt(v.minimum)}"')
    if v.maximum is not None:
        inner.append(f'max="{_fmt(v.maximum)}"')
    if v.start is not None:
        inner.append(f'start="{_fmt(v.start)}"')
    return (f'    <ScalarVariable {" ".join(attrs)}>\n'
            f'      <{v.kind} {" ".join(inner)}/>\n    </ScalarVariable>')


def _common_sections(stop_time: float, step: float) -> str:
    """Unit definitions, log categories and default experiment, shared by FMI 2.0 and 3.0."""
    units = []
    for name, (kg, m, s) in UNITS.items():
        exps = " ".join(f'{k}="{e}"' for k, e in (("kg", kg), ("m", m), ("s", s)) if e)
        units.append(f'    <Unit name="{name}"><BaseUnit {exps}/></Unit>')
    return f"""  <UnitDefinitions>
{chr(10).join(units)}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logStatusError" description="errors (invalid parameters or calls)"/>
    <Category name="logLimits" description="validity limits of the model left"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="{_fmt(float(stop_time))}"
    stepSize="{_fmt(float(step))}"/>"""


def model_description(variables, *, model_identifier: str, guid: str, description: str,
                      n_event_indicators: int, source_files, version: str,
                      stop_time: float = 60.0, step: float = 0.05) -> str:
    """The FMI 2.0 ``modelDescription.xml`` (Model Exchange and Co-Simulation) as text."""
    files = "\n".join(f'      <File name="{f}"/>' for f in source_files)
    caps = ('canGetAndSetFMUstate="true" canSerializeFMUstate="true" '
            'providesDirectionalDerivative="true"')
    outputs = [i + 1 for i, v in enumerate(variables) if v.causality == "output"]
    derivs = [i + 1 for i, v in enumerate(variables) if v.derivative_of is not None]
    unknowns = sorted(outputs + derivs)

    def listing(idx):
        return "\n".join(f'      <Unknown index="{i}"/>' for i in idx)

    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    body = "\n".join(_variable_xml(v) for v in variables)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(model_identifier)}
  guid="{guid}" description={quoteattr(description)} generationTool="bagwec {version}"
  generationDateAndTime="{now}" variableNamingConvention="flat"
  numberOfEventIndicators="{n_event_indicators}">
  <ModelExchange modelIdentifier="{model_identifier}" {caps}>
    <SourceFiles>
{files}
    </SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true"
    {caps}>
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
{_common_sections(stop_time, step)}
  <ModelVariables>
{body}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{listing(outputs)}
    </Outputs>
    <Derivatives>
{listing(derivs)}
    </Derivatives>
    <InitialUnknowns>
{listing(unknowns)}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def _variable_xml3(v: FmuVariable, vr_of_index) -> str:
    kind = {"Real": "Float64", "Integer": "Int32"}[v.kind]
    attrs = [f"name={quoteattr(v.name)}", f'valueReference="{v.vr}"',
             f"description={quoteattr(v.description)}", f'causality="{v.causality}"',
             f'variability="{v.variability}"']
    if v.initial is not None:
        attrs.append(f'initial="{v.initial}"')
    if v.unit is not None:
        attrs.append(f'unit="{v.unit}"')
    if v.derivative_of is not None:
        attrs.append(f'derivative="{vr_of_index[v.derivative_of]}"')
    if v.minimum is not None:
        attrs.append(f'min="{_fmt(v.minimum)}"')
    if v.maximum is not None:
        attrs.append(f'max="{_fmt(v.maximum)}"')
    if v.start is not None:
        attrs.append(f'start="{_fmt(v.start)}"')
    return f'    <{kind} {" ".join(attrs)}/>'


def model_description_fmi3(variables, *, model_identifier: str, token: str, description: str,
                           version: str, stop_time: float = 60.0, step: float = 0.05,
                           limit_names=()) -> str:
    """The FMI 3.0 ``modelDescription.xml`` (Model Exchange and Co-Simulation) as text.

    The same variables and value references as `model_description`, plus ``time`` (value
    reference 0) as the independent variable; FMI 3 refers to states, outputs and
    derivatives by value reference. The validity limits ``limit_names``
    (`bagwec.timedomain.model.LIMIT_NAMES`) are local variables ``limit_<name>`` (value
    references from ``VR["lim0"]``, >= 0 while valid) and the event indicators of Model
    Exchange, which also needs fmi3CompletedIntegratorStep (``needsCompletedIntegratorStep``):
    both stop the run at a limit. Co-Simulation may return early there
    (``mightReturnEarlyFromDoStep``, see bagwec/fmu/c/bagwec_fmi3.c).
    """
    caps = ('canGetAndSetFMUState="true" canSerializeFMUState="true" '
            'providesDirectionalDerivatives="true"')
    vr_of_index = {i + 1: v.vr for i, v in enumerate(variables)}
    outputs = [v.vr for v in variables if v.causality == "output"]
    derivs = [v.vr for v in variables if v.derivative_of is not None]

    def listing(tag, vrs):
        return "\n".join(f'    <{tag} valueReference="{r}"/>' for r in vrs)

    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    time_var = ('    <Float64 name="time" valueReference="0" causality="independent" '
                'variability="continuous" unit="s" description="simulation time"/>')
    limits = [f'    <Float64 name="limit_{name}" valueReference="{VR["lim0"] + j}" '
              f'causality="local" variability="continuous" description="validity limit '
              f'{name}: >= 0 while the model is valid (event indicator)"/>'
              for j, name in enumerate(limit_names)]
    body = "\n".join([time_var] + [_variable_xml3(v, vr_of_index) for v in variables] + limits)
    indicators = [VR["lim0"] + j for j in range(len(limit_names))]
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName={quoteattr(model_identifier)}
  instantiationToken="{token}" description={quoteattr(description)}
  generationTool="bagwec {version}" generationDateAndTime="{now}"
  variableNamingConvention="flat">
  <ModelExchange modelIdentifier="{model_identifier}" needsCompletedIntegratorStep="true"
    {caps}/>
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true"
    mightReturnEarlyFromDoStep="true" {caps}/>
{_common_sections(stop_time, step)}
  <ModelVariables>
{body}
  </ModelVariables>
  <ModelStructure>
{listing("Output", outputs)}
{listing("ContinuousStateDerivative", derivs)}
{listing("InitialUnknown", sorted(outputs + derivs))}
{listing("EventIndicator", indicators)}
  </ModelStructure>
</fmiModelDescription>
"""


def build_description_fmi3(model_identifier: str, source_files) -> str:
    """``sources/buildDescription.xml`` of an FMI 3.0 FMU (C99 sources, libm)."""
    files = "\n".join(f'      <SourceFile name="{f}"/>' for f in source_files)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{model_identifier}">
    <SourceFileSet language="C99">
{files}
    </SourceFileSet>
    <Library name="m"/>
  </BuildConfiguration>
</fmiBuildDescription>
"""
