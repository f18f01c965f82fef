"""An SSP 1.0 archive of the WEC FMU driven by the controller FMU (issue 16).

`write_ssp` writes a System Structure and Parameterization file (``.ssp``, a zip)::

    SystemStructure.ssd           the system: two components, three connections
    resources/wec.fmu             the WEC FMU (bagwec.fmu.export)
    resources/controller.fmu      the controller FMU (bagwec.fmu.controller)
    resources/wec.ssv             the WEC's parameter values (the sea, pto_conductance)
    resources/controller.ssv      the controller's parameter values

Connections: ``wec.p1 -> controller.p1``, ``wec.p2 -> controller.p2``,
``controller.pto_control -> wec.pto_control``. The components' parameter bindings refer to
the ``.ssv`` files (``ssd:ParameterBinding source=...``), both parameter sets named
`PARAMETER_SET`. ``ssd:DefaultExperiment`` has startTime 0, stopTime the run's duration and
the communication step (= the controller's sample_interval) as the Open Simulation
Platform's annotation ``osp:FixedStepAlgorithm baseStepSize`` (libcosim reads it; SSP 1.0 has
no step of its own).

`read_ssp` reads such a file back (the fmpy master loop of `bagwec.validation.cosim` uses
it): components, parameter values, connections, step and stop time.

How the engines read it (their sources, Dec 2026): libcosim (``cosim::ssp_loader``, via
libcosimpy ``CosimExecution.from_ssp_file``) unzips an ``.ssp``, applies the first parameter
set of each component and needs every connected variable declared as an ``ssd:Connector``;
Ecos (``ecos::load_ssp``, via ecospy ``EcosSimulation(ssp_path=...)``) groups the
parameter sets by name (``init(parameter_set=PARAMETER_SET)``) and checks that connected
connectors have the same type.
"""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET
from xml.sax.saxutils import quoteattr

__all__ = ["write_ssp", "read_ssp", "SspSystem", "sea_parameters", "CONNECTIONS",
           "PARAMETER_SET", "WEC", "CONTROLLER", "NS"]

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
#: Component names in the system.
WEC, CONTROLLER = "wec", "controller"
#: (start element, connector, end element, connector)
CONNECTIONS = ((WEC, "p1", CONTROLLER, "p1"), (WEC, "p2", CONTROLLER, "p2"),
               (CONTROLLER, "pto_control", WEC, "pto_control"))
#: The name of both parameter sets.
PARAMETER_SET = "initialValues"
#: unit -> SI base-unit exponents (kg, m, s) of the units the parameter values carry
_UNITS = {"m": (0, 1, 0), "s": (0, 0, 1), "Pa": (1, -1, -2), "m3/(s.Pa)": (-1, 4, 1),
          "1": (0, 0, 0), "W": (1, 2, -3)}


@dataclass
class SspSystem:
    """What `read_ssp` found: per component the FMU (a member of the archive) and its
    parameter values {name: (type "Real" | "Integer", value)}; the connections, the
    communication step [s] and the stop time [s]."""

    fmus: dict
    parameters: dict
    connections: tuple
    step_size: float
    stop_time: float | None
    connectors: dict = field(default_factory=dict)


def sea_parameters(sea, duration: float) -> dict:
    """The WEC FMU's parameter values of a sea state {name: (type, value, unit)}.

    sea : bagwec.config.runspec.SeaState
        regular: wave_mode 0, wave_amplitude [m], wave_period [s]; jonswap: wave_mode 1, hs
        [m], tp [s], gamma, seed, wave_duration (the run's duration, at least 1 s) [s];
        both ramp_time [s]. Calm water: wave_mode 0 with amplitude 0.
    """
    if sea.kind == "regular":
        out = {"wave_mode": ("Integer", 0, None), "wave_amplitude": ("Real", sea.amplitude, "m"),
               "wave_period": ("Real", sea.period, "s")}
    elif sea.kind == "jonswap":
        out = {"wave_mode": ("Integer", 1, None), "hs": ("Real", sea.hs, "m"),
               "tp": ("Real", sea.tp, "s"), "gamma": ("Real", sea.gamma, "1"),
               "seed": ("Integer", int(sea.seed), None),
               "wave_duration": ("Real", max(float(duration), 1.0), "s")}
    elif sea.kind == "calm":
        out = {"wave_mode": ("Integer", 0, None), "wave_amplitude": ("Real", 0.0, "m")}
    else:
        raise ValueError(f"sea kind = {sea.kind!r}: must be regular, jonswap or calm")
    out["ramp_time"] = ("Real", sea.ramp, "s")
    return out


def _variables(fmu):
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return md, {v.name: v for v in md.modelVariables}


def _check_value(fmu_name: str, var, value, what: str):
    """A parameter value within the FMU's declared range (ValueError naming it)."""
    if var is None:
        raise ValueError(f"{what}: the {fmu_name} FMU has no such variable")
    if var.causality not in ("parameter", "input"):
        raise ValueError(f"{what}: a {var.causality} of the {fmu_name} FMU, not a parameter")
    lo = None if var.min is None else float(var.min)
    hi = None if var.max is None else float(var.max)
    v = float(value)
    if not math.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
        rng = f"[{lo:g}, {hi:g}]" if lo is not None and hi is not None else "its range"
        unit = f" {var.unit}" if getattr(var, "unit", None) else ""
        raise ValueError(f"{what} = {value!r}{unit}: must be in {rng}{unit} (the {fmu_name} "
                         "FMU's declared range)")


def _connectors(variables, names):
    rows = []
    for name in names:
        v = variables[name]
        unit = f' unit="{v.unit}"' if v.unit else ""
        rows.append(f'          <ssd:Connector name="{name}" kind="{v.causality}">'
                    f'<ssc:Real{unit}/></ssd:Connector>')
    return "\n".join(rows)


def _ssv(values: dict) -> str:
    units = sorted({u for _, _, u in values.values() if u})
    unit_rows = []
    for u in units:
        kg, m, s = _UNITS[u]
        exps = " ".join(f'{k}="{e}"' for k, e in (("kg", kg), ("m", m), ("s", s)) if e)
        unit_rows.append(f'    <ssc:Unit name="{u}"><ssc:BaseUnit {exps}/></ssc:Unit>')
    rows = []
    for name, (kind, value, unit) in values.items():
        text = repr(float(value)) if kind == "Real" else str(int(value))
        u = f' unit="{unit}"' if unit else ""
        rows.append(f'    <ssv:Parameter name={quoteattr(name)}><ssv:{kind} value="{text}"{u}/>'
                    "</ssv:Parameter>")
    units_block = ("\n  <ssv:Units>\n" + "\n".join(unit_rows) + "\n  </ssv:Units>"
                   if unit_rows else "")
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="{NS['ssv']}" xmlns:ssc="{NS['ssc']}" version="1.0"
  name="{PARAMETER_SET}">
  <ssv:Parameters>
{chr(10).join(rows)}
  </ssv:Parameters>{units_block}
</ssv:ParameterSet>
"""


def write_ssp(path, wec_fmu, controller_fmu, *, sea, duration: float,
              controller_parameters: dict | None = None,
              wec_parameters: dict | None = None) -> Path:
    """Write the .ssp of the WEC FMU controlled by the controller FMU.

    Parameters
    ----------
    path : path
        The .ssp written (through a temporary file: no half-written archive).
    wec_fmu, controller_fmu : path
        The FMUs (`bagwec.fmu.export.export_fmu`, `bagwec.fmu.controller.export_controller_fmu`).
    sea : bagwec.config.runspec.SeaState
        The WEC's sea (`sea_parameters`).
    duration : float
        stopTime of the default experiment [s] (> 0); also the JONSWAP wave_duration.
    controller_parameters : dict, optional
        on_control, special_control, hold_time, sample_interval; default: the controller
        FMU's start values. The communication step is sample_interval.
    wec_parameters : dict, optional
        More WEC parameters {name: value} (e.g. pto_conductance [m3/(s Pa)]); the default
        pto_conductance is the WEC FMU's start value, written explicitly because the
        controller's values are relative to it.
    """
    from bagwec.fmu.controller import check_controller_parameters

    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration = {duration!r}: must be > 0 [s]")
    path = Path(path)
    wec_md, wec_vars = _variables(wec_fmu)
    ctrl_md, ctrl_vars = _variables(controller_fmu)
    if wec_md.coSimulation is None or ctrl_md.coSimulation is None:
        raise ValueError("both FMUs must support Co-Simulation")
    for name, vars_, fmu, causality in (("p1", wec_vars, "WEC", "output"),
                                        ("p2", wec_vars, "WEC", "output"),
                                        ("pto_control", wec_vars, "WEC", "input"),
                                        ("p1", ctrl_vars, "controller", "input"),
                                        ("p2", ctrl_vars, "controller", "input"),
                                        ("pto_control", ctrl_vars, "controller", "output")):
        if name not in vars_ or vars_[name].causality != causality:
            raise ValueError(f"the {fmu} FMU has no {causality} {name}: not a bagwec "
                             f"{'WEC' if fmu == 'WEC' else 'controller'} FMU")
    start = {n: float(ctrl_vars[n].start) for n in ("on_control", "special_control",
                                                     "hold_time", "sample_interval")}
    start.update(controller_parameters or {})
    ctrl = check_controller_parameters(**start)
    wec = sea_parameters(sea, duration)
    wec["pto_conductance"] = ("Real", float(wec_vars["pto_conductance"].start), "m3/(s.Pa)")
    for name, value in (wec_parameters or {}).items():
        var = wec_vars.get(name)
        kind = "Integer" if var is not None and var.type == "Integer" else "Real"
        unit = getattr(var, "unit", None) if var is not None else None
        wec[name] = (kind, value, unit)
    for name, (_, value, _) in wec.items():
        _check_value("WEC", wec_vars.get(name), value, name)
    ctrl_values = {n: ("Real", v, ctrl_vars[n].unit) for n, v in ctrl.items()}
    dt = ctrl["sample_interval"]
    connections = "\n".join(
        f'      <ssd:Connection startElement="{a}" startConnector="{b}" endElement="{c}" '
        f'endConnector="{d}"/>' for a, b, c, d in CONNECTIONS)
    ssd = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{NS['ssd']}" xmlns:ssc="{NS['ssc']}"
  xmlns:ssv="{NS['ssv']}" xmlns:osp="{NS['osp']}" version="1.0" name="bagwec_controlled"
  generationTool="bagwec">
  <ssd:System name="bagwec_controlled"
    description="bagwec WEC FMU with its PTO conductance set by the sampled controller FMU">
    <ssd:Elements>
      <ssd:Component name="{WEC}" type="application/x-fmu-sharedlibrary"
        source="resources/{WEC}.fmu">
        <ssd:Connectors>
{_connectors(wec_vars, ("p1", "p2", "pto_control"))}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding type="application/x-ssp-parameter-set"
            source="resources/{WEC}.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="{CONTROLLER}" type="application/x-fmu-sharedlibrary"
        source="resources/{CONTROLLER}.fmu">
        <ssd:Connectors>
{_connectors(ctrl_vars, ("p1", "p2", "pto_control"))}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding type="application/x-ssp-parameter-set"
            source="resources/{CONTROLLER}.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
{connections}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(duration)!r}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm>
          <osp:FixedStepAlgorithm baseStepSize="{dt!r}"/>
        </osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    try:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("SystemStructure.ssd", ssd)
            zf.write(wec_fmu, f"resources/{WEC}.fmu")
            zf.write(controller_fmu, f"resources/{CONTROLLER}.fmu")
            zf.writestr(f"resources/{WEC}.ssv", _ssv(wec))
            zf.writestr(f"resources/{CONTROLLER}.ssv", _ssv(ctrl_values))
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def read_ssp(path) -> SspSystem:
    """Read an .ssp written by `write_ssp` (any SSP 1.0 archive with FMU components,
    parameter bindings by ``source`` or inline, and a fixed step annotation)."""
    path = Path(path)
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        if "SystemStructure.ssd" not in names:
            raise ValueError(f"{path}: no SystemStructure.ssd (not an SSP archive)")
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        if root.get("version") != "1.0":
            raise ValueError(f"{path}: SSP version {root.get('version')!r}: must be 1.0")
        system = root.find("ssd:System", NS)
        fmus, parameters, connectors = {}, {}, {}
        for comp in system.find("ssd:Elements", NS).findall("ssd:Component", NS):
            name, source = comp.get("name"), comp.get("source")
            if source not in names:
                raise ValueError(f"{path}: component {name}: {source} not in the archive")
            fmus[name] = source
            connectors[name] = {c.get("name"): c.get("kind")
                                for c in comp.iterfind("ssd:Connectors/ssd:Connector", NS)}
            values = {}
            for binding in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                src = binding.get("source")
                if src is not None:
                    pset = ET.fromstring(zf.read(src))
                else:
                    pset = binding.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                for p in pset.iterfind("ssv:Parameters/ssv:Parameter", NS):
                    for kind in ("Real", "Integer"):
                        node = p.find(f"ssv:{kind}", NS)
                        if node is not None:
                            value = node.get("value")
                            values[p.get("name")] = (kind, float(value) if kind == "Real"
                                                     else int(value))
                break  # the first binding, as libcosim
            parameters[name] = values
        connections = tuple((c.get("startElement"), c.get("startConnector"),
                             c.get("endElement"), c.get("endConnector"))
                            for c in system.iterfind("ssd:Connections/ssd:Connection", NS))
        exp = root.find("ssd:DefaultExperiment", NS)
        step = stop = None
        if exp is not None:
            stop = float(exp.get("stopTime")) if exp.get("stopTime") else None
            algo = exp.find(".//osp:FixedStepAlgorithm", NS)
            if algo is not None:
                step = float(algo.get("baseStepSize"))
    if step is None:
        raise ValueError(f"{path}: no fixed communication step (osp:FixedStepAlgorithm)")
    return SspSystem(fmus=fmus, parameters=parameters, connections=connections,
                     step_size=step, stop_time=stop, connectors=connectors)
