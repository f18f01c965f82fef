"""Device parameters: small frozen dataclasses with validation, all SI.

The reference numbers of the tested model (Kurniawan et al., paper section 2a) live here and
only here, as defaults: float mass 157 kg (with the central pipe), bottom-cylinder mass
21.6 kg, 12 tendons of 0.58 m ending at radius 0.02 m top and bottom, 3 m of fresh water,
air tanks of 220 L, capillary PTO tubes of about 660 kPa s/m3 each (9 tubes in parallel give
73 kPa s/m3, 17 give 39 kPa s/m3). The float's cone, pipe and the cylinder's size are not
given in the paper; they have no defaults and come from the calibrated `scenarios/device.toml`.

Every constructor is keyword-only; bad input raises `FieldValueError` (a `ValueError`) with
the message ``"<Class>.<field> = <value>: must be <allowed range> [unit]"``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from numbers import Integral, Real

import numpy as np

__all__ = [
    "FieldValueError",
    "Water",
    "FloatBody",
    "Bag",
    "Cylinder",
    "AirSystem",
    "PTO",
    "Device",
    "Case",
    "BRANCHES",
    "PTO_LAWS",
]

#: Names of the three sections of the static S trajectory (paper figure 4).
BRANCHES = ("upper", "middle", "lower")
#: Flow laws of the PTO between V1 and V2.
PTO_LAWS = ("linear", "quadratic")
#: Largest number of open PTO tubes accepted (the paper uses 9..17, and 45 in section 4).
MAX_PTO_TUBES = 200
#: Largest water depth accepted [m]: the BEM's finite-depth Green function (capytaine's
#: fortran Prony decomposition) needs k h <= 1e5, i.e. h <= 5000 m at the highest BEM
#: frequency (14 rad/s); 1000 m covers every wave basin and sea site of such a device.
MAX_DEPTH = 1000.0
#: A case name: it names files (caches, run folders) and the FMU's C identifier.
CASE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Longest case name accepted.
MAX_CASE_NAME = 64


class FieldValueError(ValueError):
    """A parameter outside its allowed range.

    Attributes
    ----------
    owner : str
        Class name, e.g. ``"Bag"``.
    field : str
        Field name, e.g. ``"tendon_length"`` (dotted for cross-field checks of `Device`).
    value : object
        The offending value, in SI units.
    allowed : str
        The allowed range, with unit.
    """

    def __init__(self, owner: str, field: str, value: object, allowed: str):
        self.owner = owner
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{owner}.{field} = {value!r}: must be {allowed}")


def _real(obj, name: str, lower: float | None = None, upper: float | None = None, *,
          lower_open: bool = False, upper_open: bool = False, unit: str = "") -> None:
    """Check that ``obj.name`` is a finite real number in a range and store it as float."""
    owner = type(obj).__name__
    value = getattr(obj, name)
    unit_text = f" [{unit}]" if unit else ""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise FieldValueError(owner, name, value, f"a real number{unit_text}")
    value = float(value)
    if not math.isfinite(value):
        raise FieldValueError(owner, name, value, f"finite{unit_text}")
    parts = []
    ok = True
    if lower is not None:
        parts.append(f"{'>' if lower_open else '>='} {lower:g}")
        ok = ok and (value > lower if lower_open else value >= lower)
    if upper is not None:
        parts.append(f"{'<' if upper_open else '<='} {upper:g}")
        ok = ok and (value < upper if upper_open else value <= upper)
    if not ok:
        raise FieldValueError(owner, name, value, " and ".join(parts) + unit_text)
    object.__setattr__(obj, name, value)


def _integer(obj, name: str, lower: int | None = None, upper: int | None = None) -> None:
    """Check that ``obj.name`` is an integer (bool rejected) in a closed range."""
    owner = type(obj).__name__
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise FieldValueError(owner, name, value, "an integer")
    value = int(value)
    if (lower is not None and value < lower) or (upper is not None and value > upper):
        if upper is None:
            allowed = f">= {lower}"
        elif lower is None:
            allowed = f"<= {upper}"
        else:
            allowed = f"in {lower}..{upper}"
        raise FieldValueError(owner, name, value, allowed)
    object.__setattr__(obj, name, value)


def _check_instance(obj, name: str, cls: type) -> None:
    value = getattr(obj, name)
    if not isinstance(value, cls):
        raise FieldValueError(type(obj).__name__, name, value, f"a {cls.__name__}")


@dataclass(frozen=True, kw_only=True)
class Water:
    """Water and atmosphere.

    Parameters
    ----------
    rho : float
        Water density [kg/m3] (fresh water of the Plymouth basin).
    g : float
        Acceleration of gravity [m/s2].
    depth : float
        Water depth; the seabed is at z = -depth, 0 < depth <= `MAX_DEPTH` [m].
    p_atm : float
        Atmospheric pressure [Pa].
    gamma_air : float
        Ratio of specific heats of air, for the isentropic p-V law [-].
    rho_air_atm : float
        Air density at p_atm and 20 C [kg/m3].
    """

    rho: float = 1000.0
    g: float = 9.81
    depth: float = 3.0
    p_atm: float = 101325.0
    gamma_air: float = 1.4
    rho_air_atm: float = 1.204

    def __post_init__(self):
        _real(self, "rho", 0.0, lower_open=True, unit="kg/m3")
        _real(self, "g", 0.0, lower_open=True, unit="m/s2")
        _real(self, "depth", 0.0, MAX_DEPTH, lower_open=True, unit="m")
        _real(self, "p_atm", 0.0, lower_open=True, unit="Pa")
        _real(self, "gamma_air", 1.0, lower_open=True)
        _real(self, "rho_air_atm", 0.0, lower_open=True, unit="kg/m3")

    @property
    def rho_g(self) -> float:
        """Hydrostatic pressure gradient rho g [Pa/m]."""
        return self.rho * self.g


@dataclass(frozen=True, kw_only=True)
class FloatBody:
    """The rigid float: an inverted cone (apex down) with a central pipe below the apex.

    Parameters
    ----------
    mass : float
        Mass of the float including the central pipe [kg].
    cone_half_angle : float
        Half-angle alpha of the cone, measured from the vertical axis, 0 < alpha < pi/2 [rad].
    cone_height : float
        Height of the cone from the apex to its flat top face [m].
    pipe_length : float
        Length of the central pipe from the cone apex down to the top of the bag [m]
        (d_T of the stability criterion, paper eq. 6).
    pipe_radius : float
        Outer radius of the central pipe [m].
    cg_above_apex : float
        Height d_G of the float's centre of gravity above the cone apex [m]
        (paper eq. 6 assumes 0 <= d_G <= R_w).
    """

    mass: float = 157.0
    cone_half_angle: float
    cone_height: float
    pipe_length: float
    pipe_radius: float
    cg_above_apex: float

    def __post_init__(self):
        _real(self, "mass", 0.0, lower_open=True, unit="kg")
        _real(self, "cone_half_angle", 0.0, math.pi / 2, lower_open=True, upper_open=True,
              unit="rad")
        _real(self, "cone_height", 0.0, lower_open=True, unit="m")
        _real(self, "pipe_length", 0.0, unit="m")
        _real(self, "pipe_radius", 0.0, unit="m")
        _real(self, "cg_above_apex", 0.0, unit="m")

    @property
    def tan_alpha(self) -> float:
        """tan of the cone half-angle [-]."""
        return math.tan(self.cone_half_angle)

    @property
    def top_radius(self) -> float:
        """Radius of the cone's top face, cone_height tan(alpha) [m]."""
        return self.cone_height * self.tan_alpha

    @property
    def pipe_volume(self) -> float:
        """Displaced volume of the (fully submerged) pipe, pi r_p^2 L_p [m3]."""
        return math.pi * self.pipe_radius**2 * self.pipe_length

    def _check_draught(self, draught):
        d = np.asarray(draught, dtype=float)
        if not np.all(np.isfinite(d)) or np.any(d < 0.0) or np.any(d > self.cone_height):
            raise FieldValueError("FloatBody", "draught", draught,
                                  f"in 0..cone_height = {self.cone_height:g} [m]")
        return d

    def cone_volume(self, draught):
        """Submerged volume of the cone at a given draught of its apex.

        V_cone = (pi / 3) tan^2(alpha) d^3

        Parameters
        ----------
        draught : float or array_like
            Depth d of the cone apex below the water line, 0 <= d <= cone_height [m].

        Returns
        -------
        float or ndarray
            Submerged cone volume [m3] (the pipe is not included: see `pipe_volume`).
        """
        d = self._check_draught(draught)
        volume = math.pi / 3.0 * self.tan_alpha**2 * d**3
        return float(volume) if volume.ndim == 0 else volume

    def waterplane_radius(self, draught):
        """Radius of the water-plane section, R_w = d tan(alpha).

        Parameters
        ----------
        draught : float or array_like
            Depth d of the cone apex below the water line, 0 <= d <= cone_height [m].

        Returns
        -------
        float or ndarray
            Water-plane radius R_w [m].
        """
        d = self._check_draught(draught)
        radius = d * self.tan_alpha
        return float(radius) if radius.ndim == 0 else radius


@dataclass(frozen=True, kw_only=True)
class Bag:
    """The air bag: n tendons of fixed length over an axisymmetric membrane.

    Parameters
    ----------
    n_tendons : int
        Number of tendons (and lobes) [-].
    tendon_length : float
        Length L of one tendon from the top ring to the bottom ring [m].
    r_top : float
        Radius R_top at which the tendons end on the float's pipe [m].
    r_bottom : float
        Radius R_bot at which the tendons end on the bottom cylinder [m].
    n_elements : int
        Number N of tendon elements of the discretisation (h = L / N), N >= 4 [-].
    """

    n_tendons: int = 12
    tendon_length: float = 0.58
    r_top: float = 0.02
    r_bottom: float = 0.02
    n_elements: int = 16

    def __post_init__(self):
        _integer(self, "n_tendons", 1)
        _real(self, "tendon_length", 0.0, lower_open=True, unit="m")
        _real(self, "r_top", 0.0, unit="m")
        _real(self, "r_bottom", 0.0, unit="m")
        _integer(self, "n_elements", 4)
        span = abs(self.r_bottom - self.r_top)
        if not self.tendon_length > span:
            raise FieldValueError(
                "Bag", "tendon_length", self.tendon_length,
                f"> |r_bottom - r_top| = {span:g} [m] (tendon shorter than the end radii allow)")

    @property
    def element_length(self) -> float:
        """Length h = L / N of one tendon element [m]."""
        return self.tendon_length / self.n_elements


@dataclass(frozen=True, kw_only=True)
class Cylinder:
    """The bottom cylinder (ballast) hanging from the bag.

    Parameters
    ----------
    mass : float
        Mass of the cylinder [kg].
    radius : float
        Radius of the cylinder [m].
    height : float
        Height of the cylinder [m].
    """

    mass: float = 21.6
    radius: float
    height: float

    def __post_init__(self):
        _real(self, "mass", 0.0, lower_open=True, unit="kg")
        _real(self, "radius", 0.0, lower_open=True, unit="m")
        _real(self, "height", 0.0, lower_open=True, unit="m")

    @property
    def volume(self) -> float:
        """Displaced volume pi r^2 h [m3]."""
        return math.pi * self.radius**2 * self.height


@dataclass(frozen=True, kw_only=True)
class AirSystem:
    """The air tanks on the gantry and the air in the pipe and hose.

    Parameters
    ----------
    tank_volume : float
        Volume of one air tank [m3].
    pipe_air_volume : float
        Air volume in the bore of the central pipe and the hose; part of V1 [m3].
    v1_tank_volume : float or None
        Volume of one tank of V1 when it differs from the V2 tanks [m3]; None: tank_volume.
        A Froude-scaled prototype needs it (`bagwec.config.scaling`: the bag is solid
        geometry, so the air added to V1 follows from paper eq. 6 for the whole V1).
    """

    tank_volume: float = 0.220
    pipe_air_volume: float = 0.002
    v1_tank_volume: float | None = None

    def __post_init__(self):
        _real(self, "tank_volume", 0.0, lower_open=True, unit="m3")
        _real(self, "pipe_air_volume", 0.0, unit="m3")
        if self.v1_tank_volume is not None:
            _real(self, "v1_tank_volume", 0.0, lower_open=True, unit="m3")

    @property
    def v1_tank(self) -> float:
        """Volume of one tank of V1 [m3] (`v1_tank_volume`, else `tank_volume`)."""
        return self.tank_volume if self.v1_tank_volume is None else self.v1_tank_volume


@dataclass(frozen=True, kw_only=True)
class PTO:
    """The capillary-tube PTO between V1 and V2.

    Parameters
    ----------
    tube_resistance : float
        Pneumatic resistance of ONE open tube [Pa s/m3]; n tubes in parallel give
        R = tube_resistance / n.
    law : str
        Flow law: ``"linear"`` (capillary, the tested PTO) or ``"quadratic"`` (orifice).
    """

    tube_resistance: float = 660e3
    law: str = "linear"

    def __post_init__(self):
        _real(self, "tube_resistance", 0.0, lower_open=True, unit="Pa s/m3")
        if self.law not in PTO_LAWS:
            raise FieldValueError("PTO", "law", self.law, f"one of {', '.join(PTO_LAWS)}")


@dataclass(frozen=True, kw_only=True)
class Device:
    """The whole device: water, float, bag, bottom cylinder, air system, PTO.

    Cross-field checks: the cylinder is at least as wide as the bag's bottom ring
    (cylinder.radius >= bag.r_bottom), and the hanging parts fit in the water depth
    (pipe_length + tendon_length + cylinder.height < depth; the cone draught is not known
    before the statics, which check the full fit).
    """

    water: Water = field(default_factory=Water)
    float_body: FloatBody
    bag: Bag = field(default_factory=Bag)
    cylinder: Cylinder
    air: AirSystem = field(default_factory=AirSystem)
    pto: PTO = field(default_factory=PTO)

    def __post_init__(self):
        for name, cls in (("water", Water), ("float_body", FloatBody), ("bag", Bag),
                          ("cylinder", Cylinder), ("air", AirSystem), ("pto", PTO)):
            _check_instance(self, name, cls)
        if self.cylinder.radius < self.bag.r_bottom:
            raise FieldValueError("Device", "cylinder.radius", self.cylinder.radius,
                                  f">= bag.r_bottom = {self.bag.r_bottom:g} [m]")
        hanging = self.float_body.pipe_length + self.bag.tendon_length + self.cylinder.height
        if not hanging < self.water.depth:
            raise FieldValueError(
                "Device", "float_body.pipe_length + bag.tendon_length + cylinder.height",
                hanging, f"< water.depth = {self.water.depth:g} [m]")

    def mass_range(self, bag_volume: float) -> tuple[float, float]:
        """The masses float + cylinder that the device can carry with a given bag volume [kg].

        Archimedes for the whole device at rest: its mass is rho times the displaced volume,
        cone (up to the draught d) + pipe + bag + cylinder (the air's mass is neglected, as
        in the statics), and the water line must cut the cone, 0 < d < cone_height. So

            rho (V_pipe + V_bag + V_cyl) < M_float + M_cyl < rho (V_cone + V_pipe + V_bag + V_cyl)

        with V_cone the whole cone; outside this range no equilibrium exists.

        Parameters
        ----------
        bag_volume : float
            Mean bag volume [m3] (0: deflated).
        """
        fb = self.float_body
        below = self.water.rho * (fb.pipe_volume + bag_volume + self.cylinder.volume)
        cone = math.pi / 3.0 * fb.tan_alpha**2 * fb.cone_height**3
        return below, below + self.water.rho * cone


@dataclass(frozen=True, kw_only=True)
class Case:
    """One test condition (paper Tables 1 and 2).

    Parameters
    ----------
    name : str
        Case name, e.g. ``"M"``: ASCII letters, digits, ``_``, ``-`` and ``.``, starting
        with a letter or digit, at most `MAX_CASE_NAME` characters (it names files and the
        FMU's C identifier).
    bag_volume : float
        Mean bag volume; 0 means deflated [m3].
    tanks_v1 : int
        Number of air tanks added to V1 [-].
    tanks_v2 : int
        Number of air tanks making up V2 [-].
    pto_tubes : int
        Number of open PTO tubes [-].
    pressure_table : float or None
        The paper's tabulated mean gauge pressure in the bag, kept as a check [Pa].
    branch : str or None
        Section of the S trajectory: ``"upper"``, ``"middle"``, ``"lower"`` or None.
    """

    name: str
    bag_volume: float
    tanks_v1: int
    tanks_v2: int
    pto_tubes: int
    pressure_table: float | None = None
    branch: str | None = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise FieldValueError("Case", "name", self.name, "a non-empty string")
        if len(self.name) > MAX_CASE_NAME or not CASE_NAME.match(self.name):
            long = len(self.name) > MAX_CASE_NAME
            raise FieldValueError(
                "Case", "name", self.name, f"1 to {MAX_CASE_NAME} characters: ASCII letters, "
                "digits, '_', '-' and '.', starting with a letter or digit (it names files "
                "and the FMU)" + (f"; got {len(self.name)} characters" if long else ""))
        _real(self, "bag_volume", 0.0, unit="m3")
        _integer(self, "tanks_v1", 0)
        _integer(self, "tanks_v2", 0)
        _integer(self, "pto_tubes", 0, MAX_PTO_TUBES)
        if self.pressure_table is not None:
            _real(self, "pressure_table", 0.0, lower_open=True, unit="Pa")
        if self.branch is not None and self.branch not in BRANCHES:
            raise FieldValueError("Case", "branch", self.branch,
                                  f"one of {', '.join(BRANCHES)} or None")
        if self.inflated:
            if self.tanks_v1 < 1:
                raise FieldValueError("Case", "tanks_v1", self.tanks_v1,
                                      ">= 1 for an inflated bag (zero tanks where V1 needs air)")
            if self.tanks_v2 < 1:
                raise FieldValueError("Case", "tanks_v2", self.tanks_v2,
                                      ">= 1 for an inflated bag (zero tanks where V2 needs air)")
            if self.pto_tubes < 1:
                raise FieldValueError("Case", "pto_tubes", self.pto_tubes,
                                      f"in 1..{MAX_PTO_TUBES} for an inflated bag")

    @property
    def inflated(self) -> bool:
        """True if the mean bag volume is positive."""
        return self.bag_volume > 0.0

    def pto_resistance(self, device: Device) -> float:
        """Pneumatic resistance of the open tubes in parallel, R = R_tube / n [Pa s/m3].

        Returns ``math.inf`` when no tube is open (closed PTO, no flow).
        """
        if self.pto_tubes == 0:
            return math.inf
        return device.pto.tube_resistance / self.pto_tubes

    def v1_mean(self, device: Device) -> float:
        """Mean volume of chamber 1: bag + pipe and hose + n1 V1 tanks [m3]."""
        return self.bag_volume + device.air.pipe_air_volume + self.tanks_v1 * device.air.v1_tank

    def v2_mean(self, device: Device) -> float:
        """Volume of chamber 2: n2 tanks [m3]."""
        return self.tanks_v2 * device.air.tank_volume
