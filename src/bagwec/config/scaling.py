"""Froude scaling of a device and case to full scale: the ``[scale]`` section.

A scenario file may hold::

    [scale]
    factor = 20.0           # length scale S = L_prototype / L_model, S >= 1
    water = "sea"           # water of the prototype: "sea" (1025 kg/m3) or "fresh" (1000)
    air_volumes = "eq6"     # "eq6" (paper eq. 6, default) or "cube" (S^3 alone)
    p_prototype_m = 24.6    # optional: prototype mean gauge pressure for eq. 6 [m of
                            # prototype water]; default S x case.pressure_table_m
    applied = false         # true: the file's values are the prototype's already (written
                            # by `bagwec scale`): only the Froude-scaled defaults apply

`bagwec.config.scenario.load_scenario` applies it where the scenario is loaded: the
`Scenario` it returns is the prototype (its ``model`` attribute the model-scale scenario it
was scaled from), so every command, through `bagwec.assemble`, runs the prototype.

Froude scaling (length ratio S, density ratio r = rho_prototype / rho_model, g unchanged):

==================  =========================  ====================================
quantity            unit                       prototype / model
==================  =========================  ====================================
length, depth       m                          S
time, period        s                          S^0.5
frequency           rad/s                      S^-0.5
mass                kg                         r S^3
force               N = kg m s^-2              r S^3
pressure            Pa = rho g L               r S
pressure head       m of water                 S
volume (solid)      m3                         S^3
PTO resistance      Pa s/m3                    r S^-1.5 (derivation below)
==================  =========================  ====================================

PTO resistance. R = Delta p / Q [Pa s/m3] with the pressure Delta p ~ rho g L and the
volume flow Q ~ L^3 / T ~ L^3 / (L/g)^0.5 = L^2.5 g^0.5, so R ~ rho g L / (L^2.5 g^0.5)
= rho g^0.5 L^-1.5: R_p / R_m = r S^-1.5. (The absorbed power Delta p Q then scales as
rho g^1.5 L^3.5, the Froude power scale r S^3.5.) The number of open tubes is kept; the
resistance of one tube is scaled.

Air volumes (paper eq. 6). The air of a chamber of mean volume V at mean absolute pressure
p_abs = p_atm + P (P the mean gauge pressure) is a spring: a small change dV gives
dp = -gamma p_abs dV / V (isentropic). For the bag to deform as in the model, a Froude-
scaled volume change (S^3) must give a Froude-scaled pressure change (r S), so the air
stiffness k = gamma p_abs / V must scale as pressure / volume = r S / S^3 = r S^-2:

    gamma p_abs,p / V_p = r S^-2 gamma p_abs,m / V_m
    =>  V_m / V_p = r S^-2 p_abs,m / p_abs,p = r S^-2 (p_atm + P_m) / (p_atm + P_p),

and with P_m = P_p / (r S) (the gauge pressure is Froude-scaled; p_atm and gamma are not):

    V_m / V_p = (1 / S^3) (r S p_atm + P_p) / (p_atm + P_p),

which for r = 1 is the paper's eq. 6,
V_model / V_prototype = (1/s^3) (P_atm s + P_prototype) / (P_atm + P_prototype), with
P_prototype the prototype's mean internal pressure, GAUGE (p_atm + P_prototype is the
absolute pressure of the derivation). The rule holds for the whole chambers V1 (bag +
pipe/hose air + n1 tanks) and V2 (n2 tanks). The bag is solid geometry (x S^3), so the air
added to V1 takes what remains: each V2 tank and the pipe/hose air are scaled by the eq. 6
ratio f = V_p / V_m, and the V1 tanks get their own size (``[air] v1_tank_volume_L``) so
that V1_p = f V1_m exactly:

    v1_tank_p = (f V1_m - S^3 V_bag,m - f V_pipe,m) / n1.

The isentropic law itself is nonlinear (p_abs V^gamma constant) and p_atm does not scale,
so only the linearised air spring is exactly similar; the nonlinear model agrees with the
model-scale one to second order in the wave amplitude. ``air_volumes = "cube"`` scales
every air volume by S^3 alone (the naive rule the paper's eq. 6 corrects): the absolute
pressure p_atm + P grows less than r S (p_atm does not scale), so the air is then softer at
full scale than similarity requires (by (p_atm + P_p) / (r S p_atm + P_p), 0.150 for case M
at 1:20 in sea water) and the bag deforms more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Real

from bagwec.config.device import PTO, AirSystem, Bag, Case, Cylinder, Device, FloatBody

__all__ = ["ScaleSpec", "SCALE_KEYS", "WATER_DENSITIES", "AIR_VOLUME_RULES", "MAX_FACTOR",
           "ScaleError", "parse_scale", "air_volume_ratio", "scale_device_case",
           "froude_ratios"]

#: Density of the prototype's water [kg/m3].
WATER_DENSITIES = {"sea": 1025.0, "fresh": 1000.0}
#: How the air volumes are scaled.
AIR_VOLUME_RULES = ("eq6", "cube")
#: Largest length scale accepted: 1:200 (a 1 m model float at 200 m is already beyond any
#: device of this kind; the BEM's depth limit `bagwec.config.device.MAX_DEPTH` comes first).
MAX_FACTOR = 200.0
#: [scale] key -> meaning.
SCALE_KEYS = {
    "factor": f"length scale S = L_prototype / L_model, a number in [1, {MAX_FACTOR:g}]",
    "water": 'water of the prototype: one of "sea" (1025 kg/m3), "fresh" (1000 kg/m3)',
    "air_volumes": 'air-volume rule: "eq6" (paper eq. 6) or "cube" (S^3 alone)',
    "p_prototype_m": "prototype mean gauge pressure for eq. 6, > 0 [m of prototype water]",
    "applied": "true if the file's values are already the prototype's (bagwec scale)",
}


class ScaleError(ValueError):
    """A ``[scale]`` section that cannot be applied (the loader turns it into a
    `bagwec.config.scenario.ScenarioError`)."""


@dataclass(frozen=True, kw_only=True)
class ScaleSpec:
    """A validated ``[scale]`` section.

    Attributes
    ----------
    factor : float
        Length scale S >= 1 [-].
    water : str
        "sea" or "fresh".
    air_volumes : str
        "eq6" or "cube".
    p_prototype_m : float or None
        Prototype mean gauge pressure used by eq. 6 [m of prototype water]; None: S times the
        case's ``pressure_table_m``.
    applied : bool
        The file's device and case are the prototype's already (written by ``bagwec
        scale``): nothing is scaled at loading, the section only records the scale (the
        Froude-scaled defaults of [sea], [run] and the commands).
    """

    factor: float
    water: str = "sea"
    air_volumes: str = "eq6"
    p_prototype_m: float | None = None
    applied: bool = False

    def __post_init__(self):
        f = self.factor
        if (isinstance(f, bool) or not isinstance(f, Real) or not math.isfinite(f)
                or not 1.0 <= f <= MAX_FACTOR):
            raise ScaleError(f"scale.factor = {f!r}: must be a finite number in "
                             f"[1, {MAX_FACTOR:g}] (length scale prototype / model)")
        object.__setattr__(self, "factor", float(f))
        if self.water not in WATER_DENSITIES:
            raise ScaleError(f"scale.water = {self.water!r}: must be one of "
                             + ", ".join(f'"{k}" ({v:g} kg/m3)'
                                         for k, v in WATER_DENSITIES.items()))
        if self.air_volumes not in AIR_VOLUME_RULES:
            raise ScaleError(f"scale.air_volumes = {self.air_volumes!r}: must be one of "
                             + ", ".join(f'"{k}"' for k in AIR_VOLUME_RULES))
        p = self.p_prototype_m
        if p is not None and (isinstance(p, bool) or not isinstance(p, Real)
                              or not math.isfinite(p) or not p > 0):
            raise ScaleError(f"scale.p_prototype_m = {p!r}: must be a finite number > 0 "
                             "[m of prototype water]")
        if p is not None:
            object.__setattr__(self, "p_prototype_m", float(p))
        if not isinstance(self.applied, bool):
            raise ScaleError(f"scale.applied = {self.applied!r}: must be true or false")

    @property
    def rho(self) -> float:
        """Density of the prototype's water [kg/m3]."""
        return WATER_DENSITIES[self.water]


def parse_scale(table, where: str) -> ScaleSpec:
    """The `ScaleSpec` of a ``[scale]`` table; ``where`` names the file for messages.

    Raises
    ------
    ScaleError
        Not a table, unknown key, missing factor, a value outside its range (naming the
        field, the value and the allowed values).
    """
    if not isinstance(table, dict):
        raise ScaleError(f"{where}: scale = {table!r}: must be a table [scale]")
    for key in table:
        if key not in SCALE_KEYS:
            raise ScaleError(f"{where}: [scale]: unknown key {key!r}; allowed: "
                             f"{', '.join(SCALE_KEYS)}")
    if "factor" not in table:
        raise ScaleError(f"{where}: [scale] is missing required key 'factor' "
                         f"({SCALE_KEYS['factor']})")
    try:
        return ScaleSpec(**table)
    except ScaleError as exc:
        raise ScaleError(f"{where}: {exc}") from None


def froude_ratios(spec: ScaleSpec, rho_model: float) -> dict[str, float]:
    """Prototype / model ratios of the Froude scaling (see the module table).

    Keys: ``length``, ``time``, ``frequency``, ``density``, ``mass``, ``force``,
    ``pressure``, ``pressure_head``, ``volume``, ``power``, ``pto_resistance``,
    ``added_mass``, ``damping``, ``excitation`` (force per wave amplitude, N/m).
    """
    s, r = spec.factor, spec.rho / rho_model
    return {
        "length": s, "time": s**0.5, "frequency": s**-0.5, "density": r,
        "mass": r * s**3, "force": r * s**3, "pressure": r * s, "pressure_head": s,
        "volume": s**3, "power": r * s**3.5, "pto_resistance": r * s**-1.5,
        "added_mass": r * s**3,           # kg
        "damping": r * s**2.5,            # kg/s = rho L^2.5 g^0.5
        "excitation": r * s**2,           # N/m = rho g L^2
    }


def air_volume_ratio(spec: ScaleSpec, p_atm: float, p_prototype: float,
                     rho_model: float) -> float:
    """V_prototype / V_model of an air chamber (module docstring; paper eq. 6).

    eq6: V_model / V_prototype = (1/S^3) (r S p_atm + P_prototype) / (p_atm + P_prototype),
    r = rho_prototype / rho_model (r = 1: the paper's eq. 6); cube: S^3.

    Parameters
    ----------
    spec : ScaleSpec
    p_atm : float
        Atmospheric pressure (not scaled) [Pa].
    p_prototype : float
        Prototype mean gauge pressure [Pa].
    rho_model : float
        Density of the model's water [kg/m3].
    """
    s = spec.factor
    if spec.air_volumes == "cube":
        return s**3
    r = spec.rho / rho_model
    return s**3 * (p_atm + p_prototype) / (r * s * p_atm + p_prototype)


def scale_device_case(device: Device, case: Case, spec: ScaleSpec) -> tuple[Device, Case]:
    """The Froude-scaled prototype of a model-scale device and case.

    Every length x S, mass x r S^3, water depth x S, water density -> the prototype's,
    PTO tube resistance x r S^-1.5, the pressure table (metres of water) x S, the air volumes
    by eq. 6 (`air_volume_ratio`) or S^3; p_atm, gamma_air, the air density and g are not
    scaled. The case name gets the suffix ``_S<factor>`` (e.g. ``M_S20``).

    Raises
    ------
    ScaleError
        eq. 6 without a mean pressure (no ``p_prototype_m`` and no ``pressure_table_m``);
        V1 of the prototype too small for its bag (no positive V1 tank volume).
    """
    s = spec.factor
    w = device.water
    r = spec.rho / w.rho
    mass = r * s**3
    water = replace(w, rho=spec.rho, depth=w.depth * s)
    fb = device.float_body
    float_body = FloatBody(mass=fb.mass * mass, cone_half_angle=fb.cone_half_angle,
                           cone_height=fb.cone_height * s, pipe_length=fb.pipe_length * s,
                           pipe_radius=fb.pipe_radius * s, cg_above_apex=fb.cg_above_apex * s)
    b = device.bag
    bag = Bag(n_tendons=b.n_tendons, tendon_length=b.tendon_length * s, r_top=b.r_top * s,
              r_bottom=b.r_bottom * s, n_elements=b.n_elements)
    c = device.cylinder
    cylinder = Cylinder(mass=c.mass * mass, radius=c.radius * s, height=c.height * s)
    pto = PTO(tube_resistance=device.pto.tube_resistance * r * s**-1.5, law=device.pto.law)
    p_table = None if case.pressure_table is None else case.pressure_table * r * s
    air = device.air
    if spec.air_volumes == "eq6" and case.inflated:
        if spec.p_prototype_m is not None:
            p_proto = spec.p_prototype_m * spec.rho * w.g
        elif p_table is not None:
            p_proto = p_table
        else:
            raise ScaleError(f"scale.air_volumes = 'eq6' for case {case.name}: needs the "
                             "prototype's mean gauge pressure: give scale.p_prototype_m "
                             "[m of prototype water] or case.pressure_table_m")
        f = air_volume_ratio(spec, w.p_atm, p_proto, w.rho)
    else:
        f = s**3
    v1_tank_m = air.v1_tank
    if case.tanks_v1 > 0:
        v1_tank = (f * case.v1_mean(device) - s**3 * case.bag_volume
                   - f * air.pipe_air_volume) / case.tanks_v1
    else:
        v1_tank = f * v1_tank_m
    if not v1_tank > 0:
        raise ScaleError(
            f"scale (factor {s:g}, air_volumes {spec.air_volumes!r}): the prototype's V1 by "
            f"eq. 6 ({f * case.v1_mean(device):.4g} m3) is smaller than its bag and pipe air "
            f"({s**3 * case.bag_volume + f * air.pipe_air_volume:.4g} m3): no V1 tank volume "
            "> 0 gives it; more V1 tanks at model scale, or a lower p_prototype_m")
    new_air = AirSystem(tank_volume=air.tank_volume * f, pipe_air_volume=air.pipe_air_volume * f,
                        v1_tank_volume=v1_tank)
    new_device = Device(water=water, float_body=float_body, bag=bag, cylinder=cylinder,
                        air=new_air, pto=pto)
    suffix = f"_S{s:g}".replace(".", "p")
    new_case = replace(case, name=(case.name + suffix)[:64], bag_volume=case.bag_volume * s**3,
                       pressure_table=p_table)
    return new_device, new_case
