"""The FMU's parameters and inputs, written once: defaults, ranges, units, descriptions.

This table generates the ``<ModelVariables>`` entries of both FMI versions
(`bagwec.fmu.description.fmu_variables`) and the C header ``bagwec_parameters.h``
(`c_header`, written by `bagwec.fmu.export.generate_sources`) whose defaults and limits the
C wrapper uses for its checks, so the XML and the C cannot disagree: no range or default
is written in the C by hand. The sea defaults are the project's
(`bagwec.config.runspec.SEA_DEFAULTS`); ``wave_mode`` defaults to the regular wave and
``wave_duration`` (3 h) to the length of a standard sea state.

Value references: the real parameters are ``VR["par0"] + i`` in `REAL_PARAMETERS` order,
the integer ones ``VR[name]`` (`bagwec.fmu.description.VR`).
"""

from __future__ import annotations

from typing import NamedTuple

from bagwec.config.runspec import SEA_DEFAULTS
from bagwec.timedomain.waves import JONSWAP_BAND, REPEAT_FACTOR

__all__ = ["Parameter", "REAL_PARAMETERS", "case_parameters", "INTEGER_PARAMETERS",
           "PARAMETERS", "PTO_CONTROL", "FROUDE_EXPONENTS", "EXCITATION_INPUT", "INPUTS",
           "c_header"]


class Parameter(NamedTuple):
    """One row of the table: a parameter, or an input (causality "input")."""

    name: str
    unit: str | None
    default: float | int | None  # None: the case's value (pto_conductance)
    minimum: float | int
    maximum: float | int
    description: str
    type: str = "Real"  # "Real" (FMI 3 Float64) or "Integer" (Int32)
    causality: str = "parameter"
    variability: str = "fixed"


def _sea_default(key: str, unit: str):
    """`SEA_DEFAULTS[key]`, checking that its unit is the FMU variable's ("" is "1")."""
    value, sea_unit = SEA_DEFAULTS[key]
    if (sea_unit or "1") != unit:
        raise ValueError(f"SEA_DEFAULTS[{key!r}] is in {sea_unit!r}, the FMU uses {unit!r}")
    return value


#: Real parameters in value-reference order (VR["par0"] + i).
REAL_PARAMETERS = (
    Parameter("wave_amplitude", "m", _sea_default("amplitude_m", "m"), 0.0, 1.0,
              "regular wave amplitude (wave_mode 0)"),
    # None: from the case's excitation table (case_parameters), the periods it covers
    Parameter("wave_period", "s", _sea_default("period_s", "s"), None, None,
              "regular wave period (wave_mode 0), within the hydrodynamic table"),
    Parameter("hs", "m", _sea_default("hs_m", "m"), 1e-6, 2.0,
              "JONSWAP significant wave height (wave_mode 1)"),
    Parameter("tp", "s", _sea_default("tp_s", "s"), None, None,
              "JONSWAP peak period (wave_mode 1), within the hydrodynamic table"),
    Parameter("gamma", "1", _sea_default("gamma", "1"), 1.0, 10.0,
              "JONSWAP peak enhancement factor (wave_mode 1)"),
    Parameter("ramp_time", "s", _sea_default("ramp_s", "s"), 0.0, 1e6,
              "half-cosine start-up ramp of the waves"),
    Parameter("pto_conductance", "m3/(s.Pa)", None, 0.0, 1.0,
              "PTO volume conductance 1/R (capillary tubes), multiplied by the input "
              "pto_control"),
    # at most 1e5 s: ~2e5 components and a 2^19-point grid transform (a few s at
    # initialisation); 1e7 s needed 2e7 components (several GB)
    Parameter("wave_duration", "s", 10800.0, 1.0, 1e5,
              f"length of the JONSWAP realisation: repeat period {REPEAT_FACTOR:g} wave_duration "
              "sets the frequency step (as bagwec.timedomain.waves.irregular_wave)"),
    Parameter("wave_dt", "s", 0.25, 1e-3, 2.0,
              "knot spacing of the JONSWAP excitation: quintic Hermite in between, as bagwec "
              "simulate's input (hold x dt = 5 x 0.05 s)"),
    Parameter("step_size", "s", 0.025, 1e-5, 1.0,
              "largest internal step of Co-Simulation (exponential integrator ETD2RK)"),
)
#: Integer parameters (value references VR[name]).
INTEGER_PARAMETERS = (
    Parameter("wave_mode", None, 0, 0, 2,
              "0 regular wave, 1 JONSWAP sea, 2 external excitation inputs only",
              type="Integer"),
    Parameter("seed", None, _sea_default("seed", "1"), 0, 2**31 - 1,
              "SplitMix64 seed of the JONSWAP phases (0 .. 2^31-1)", type="Integer"),
)
PARAMETERS = REAL_PARAMETERS + INTEGER_PARAMETERS
#: The control input (VR["pto_control"]).
PTO_CONTROL = Parameter("pto_control", "1", 1.0, 0.0, 1e6,
                        "PTO conductance factor (control input): effective conductance = "
                        "pto_conductance * pto_control", causality="input",
                        variability="continuous")
#: The external forces, one input per BEM basis mode (VR["exc0"] + b): the name and the
#: description are templates of the mode's name.
EXCITATION_INPUT = Parameter("excitation_{mode}", "N", 0.0, -1e9, 1e9,
                             "external excitation force on the BEM basis mode {mode}, added "
                             "to the wave excitation", causality="input",
                             variability="continuous")
INPUTS = (PTO_CONTROL, EXCITATION_INPUT)


#: Froude scaling of the defaults and maxima of the table for a device of another size
#: (length scale S): parameter -> (exponent of S on the default, exponent on the maximum).
#: Lengths scale with S, times with S^0.5; wave_duration is a sea-state length (3 h at any
#: scale) and keeps its value.
FROUDE_EXPONENTS = {"wave_amplitude": (1.0, 1.0), "hs": (1.0, 1.0), "wave_period": (0.5, 0.0),
                    "tp": (0.5, 0.0), "ramp_time": (0.5, 0.0), "wave_dt": (0.5, 0.5),
                    "step_size": (0.5, 0.5)}


def case_parameters(pto_conductance: float, omega_range: tuple[float, float], *,
                    length_scale: float = 1.0):
    """`REAL_PARAMETERS` with the case's values filled in: the default conductance
    [m3/(s Pa)] and the ranges of ``wave_period`` and ``tp``, the periods 2 pi / omega of the
    excitation table's frequencies ``omega_range`` [rad/s] (initialisation refuses a
    regular wave outside the table, and a peak outside it leaves the JONSWAP band nearly
    empty), shrunk by 1e-9 relatively so that the ends are accepted after rounding. A device of
    another size than the tank model (``length_scale`` S, e.g.
    `bagwec.statics.chain.length_ratio` of a Froude-scaled prototype) gets the defaults and
    maxima Froude-scaled (`FROUDE_EXPONENTS`): the sea defaults of the tank's SEA_DEFAULTS
    become the prototype's."""
    import math

    w_lo, w_hi = (float(w) for w in omega_range)
    if not 0.0 < w_lo < w_hi:
        raise ValueError(f"omega_range = {omega_range!r}: must be 0 < min < max")
    periods = (2 * math.pi / w_hi * (1 + 1e-9), 2 * math.pi / w_lo * (1 - 1e-9))
    out = []
    for p in REAL_PARAMETERS:
        if p.name in FROUDE_EXPONENTS and length_scale != 1.0:
            e_default, e_max = FROUDE_EXPONENTS[p.name]
            p = p._replace(default=p.default * length_scale**e_default,
                           maximum=None if p.maximum is None
                           else p.maximum * length_scale**e_max)
        if p.default is None:
            p = p._replace(default=float(pto_conductance))
        if p.minimum is None:
            p = p._replace(minimum=periods[0], maximum=periods[1])
            if not periods[0] <= p.default <= periods[1]:
                raise ValueError(f"default {p.name} = {p.default} s outside the periods "
                                 f"{periods} of the excitation table")
        out.append(p)
    return tuple(out)


def _c_double(value) -> str:
    text = repr(float(value))
    return f"({text})" if value < 0 else text


def _c_array(ctype: str, name: str, values) -> str:
    return f"static const {ctype} {name}[BW_N_REAL_PAR] = {{{', '.join(values)}}};"


def c_header(pto_conductance: float, omega_range: tuple[float, float], *,
             length_scale: float = 1.0) -> str:
    """``bagwec_parameters.h``: the table for the C (`case_parameters`: defaults with the
    case's conductance [m3/(s Pa)], limits, names, the enum of the real parameters'
    indices; ``length_scale`` as there)."""
    real = case_parameters(pto_conductance, omega_range, length_scale=length_scale)
    enum = ", ".join(f"BW_P_{p.name.upper()}" for p in real)
    lines = [
        "/* Generated by bagwec.fmu.parameters: defaults and limits of the FMU's parameters",
        " * and inputs, the same table as the modelDescription.xml. Do not edit. */",
        "#ifndef BAGWEC_PARAMETERS_H", "#define BAGWEC_PARAMETERS_H", "",
        "/* real parameters in value-reference order (BW_VR_PAR0 + index) */",
        f"#define BW_N_REAL_PAR {len(real)}",
        f"enum {{ {enum} }};",
        "static const char *const bw_real_par_names[BW_N_REAL_PAR] = {"
        + ", ".join(f'"{p.name}"' for p in real) + "};",
        _c_array("double", "bw_real_par_default", [_c_double(p.default) for p in real]),
        _c_array("double", "bw_real_par_min", [_c_double(p.minimum) for p in real]),
        _c_array("double", "bw_real_par_max", [_c_double(p.maximum) for p in real]), ""]
    for p in INTEGER_PARAMETERS:
        key = p.name.upper()
        lines += [f"#define BW_{key}_DEFAULT {int(p.default)}",
                  f"#define BW_{key}_MIN {int(p.minimum)}",
                  f"#define BW_{key}_MAX {int(p.maximum)}"]
    lines += ["", f"#define BW_PTO_CONTROL_DEFAULT {_c_double(PTO_CONTROL.default)}",
              f"#define BW_PTO_CONTROL_MIN {_c_double(PTO_CONTROL.minimum)}",
              f"#define BW_PTO_CONTROL_MAX {_c_double(PTO_CONTROL.maximum)}",
              f"#define BW_EXCITATION_MIN {_c_double(EXCITATION_INPUT.minimum)}",
              f"#define BW_EXCITATION_MAX {_c_double(EXCITATION_INPUT.maximum)}", "",
              "/* the JONSWAP realisation (bagwec.timedomain.waves) */",
              f"#define BW_REPEAT_FACTOR {_c_double(REPEAT_FACTOR)}",
              f"#define BW_JONSWAP_BAND_LO {_c_double(JONSWAP_BAND[0])}",
              f"#define BW_JONSWAP_BAND_HI {_c_double(JONSWAP_BAND[1])}",
              "", "#endif", ""]
    return "\n".join(lines)
