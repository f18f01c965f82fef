"""Scenario files: TOML in, validated `Device` and `Case` out.

A device file holds the sections ``[water]``, ``[float]``, ``[bag]``, ``[cylinder]``,
``[air]``, ``[pto]``. A case file says ``device = "device.toml"`` (a path relative to the
case file), may override any device key in its own device sections, and holds ``[case]``.
Keys carry their unit in their name where it is not SI-obvious (litres, degrees, metres of
water); inside bagwec everything is SI.

A ``[scale]`` section (`bagwec.config.scaling`) makes the loaded scenario the Froude-scaled
prototype of the model-scale one the file describes (kept in `Scenario.model`).

Sections ``[sea]`` and ``[run]`` are known but their contents are checked by their owners
(waves, the run command); they are handed on untouched in `Scenario.extras`. Any other
top-level section or key, and any unknown key inside a device or case section, is an error.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from numbers import Integral, Real
from pathlib import Path

from bagwec.config.device import (
    PTO,
    AirSystem,
    Bag,
    Case,
    Cylinder,
    Device,
    FieldValueError,
    FloatBody,
    Water,
)
from bagwec.config.scaling import ScaleError, ScaleSpec, parse_scale, scale_device_case

__all__ = [
    "ScenarioError",
    "Scenario",
    "load_scenario",
    "load_device",
    "dump_device_toml",
    "DEVICE_KEYS",
    "CASE_KEYS",
    "EXTRA_SECTIONS",
]

#: Sections whose contents are validated by their owners, not here.
EXTRA_SECTIONS = ("sea", "run")


class ScenarioError(ValueError):
    """A scenario file that cannot be turned into a valid device and case."""


# --- unit conversions at the edge -------------------------------------------------------

def _identity(x: float) -> float:
    return x


def _litre_to_m3(x: float) -> float:
    return x / 1000.0


def _m3_to_litre(x: float) -> float:
    return x * 1000.0


@dataclass(frozen=True)
class _Key:
    """One TOML key: the dataclass field it fills, its kind and its unit conversion."""

    field: str
    kind: str  # "real", "int" or "str"
    to_si: object = _identity
    from_si: object = _identity
    unit: str = ""


def _real_key(name, unit="", to_si=_identity, from_si=_identity):
    return _Key(name, "real", to_si, from_si, unit)


#: section -> (dataclass, Device attribute, {toml key: _Key})
DEVICE_KEYS: dict[str, tuple[type, str, dict[str, _Key]]] = {
    "water": (Water, "water", {
        "rho_kg_m3": _real_key("rho", "kg/m3"),
        "g_m_s2": _real_key("g", "m/s2"),
        "depth_m": _real_key("depth", "m"),
        "p_atm_Pa": _real_key("p_atm", "Pa"),
        "gamma_air": _real_key("gamma_air"),
        "rho_air_atm_kg_m3": _real_key("rho_air_atm", "kg/m3"),
    }),
    "float": (FloatBody, "float_body", {
        "mass_kg": _real_key("mass", "kg"),
        "cone_half_angle_deg": _real_key("cone_half_angle", "deg", math.radians, math.degrees),
        "cone_height_m": _real_key("cone_height", "m"),
        "pipe_length_m": _real_key("pipe_length", "m"),
        "pipe_radius_m": _real_key("pipe_radius", "m"),
        "cg_above_apex_m": _real_key("cg_above_apex", "m"),
    }),
    "bag": (Bag, "bag", {
        "n_tendons": _Key("n_tendons", "int"),
        "tendon_length_m": _real_key("tendon_length", "m"),
        "r_top_m": _real_key("r_top", "m"),
        "r_bottom_m": _real_key("r_bottom", "m"),
        "n_elements": _Key("n_elements", "int"),
    }),
    "cylinder": (Cylinder, "cylinder", {
        "mass_kg": _real_key("mass", "kg"),
        "radius_m": _real_key("radius", "m"),
        "height_m": _real_key("height", "m"),
    }),
    "air": (AirSystem, "air", {
        "tank_volume_L": _real_key("tank_volume", "L", _litre_to_m3, _m3_to_litre),
        "pipe_air_volume_L": _real_key("pipe_air_volume", "L", _litre_to_m3, _m3_to_litre),
        "v1_tank_volume_L": _real_key("v1_tank_volume", "L", _litre_to_m3, _m3_to_litre),
    }),
    "pto": (PTO, "pto", {
        "tube_resistance_Pa_s_m3": _real_key("tube_resistance", "Pa s/m3"),
        "law": _Key("law", "str"),
    }),
}

#: [case] keys -> meaning (converted by hand in `_build_case`).
CASE_KEYS = {
    "name": "case name (string)",
    "bag_volume_L": "mean bag volume [L]",
    "tanks": 'V1 + V2 tanks, a string "n1+n2"',
    "pto_tubes": "number of open PTO tubes (integer)",
    "pressure_table_m": "tabulated mean gauge pressure [m of water]",
    "branch": 'section of the S trajectory: "upper", "middle" or "lower"',
}

_TANKS = re.compile(r"^\s*(\d+)\s*\+\s*(\d+)\s*$")
_REQUIRED_CASE_KEYS = ("name", "bag_volume_L", "tanks", "pto_tubes")


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A loaded case file.

    Attributes
    ----------
    name : str
        The case name (``[case] name``).
    device : Device
        The device, with the case file's overrides applied.
    case : Case
        The test condition.
    path : Path
        The case file.
    extras : dict
        The raw contents of the known extra sections (``sea``, ``run``), checked by their
        owners.
    scale : ScaleSpec or None
        The file's ``[scale]`` section: then ``device`` and ``case`` are the Froude-scaled
        prototype (`bagwec.config.scaling.scale_device_case`).
    model : Scenario or None
        With ``scale``: the model-scale scenario the prototype was scaled from (None for a
        file written by ``bagwec scale``, ``applied = true``: its values are full scale).
    """

    name: str
    device: Device
    case: Case
    path: Path
    extras: dict = field(default_factory=dict)
    scale: ScaleSpec | None = None
    model: Scenario | None = field(default=None, repr=False)

    @property
    def length_scale(self) -> float:
        """The Froude length scale S of the scenario (1 at model scale) [-]."""
        return 1.0 if self.scale is None else self.scale.factor


# --- reading ----------------------------------------------------------------------------

def _read_toml(path: Path, what: str = "scenario file", named_by: str = "") -> dict:
    """The TOML of a file; every way it can fail is a `ScenarioError` naming the file.

    ``what`` says what the file is ("scenario file", "device file"), ``named_by`` where its
    path came from (e.g. ``"<case file>: device = 'device.toml'"``), for the message.
    """
    where = f"{named_by}: " if named_by else ""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise ScenarioError(f"{where}{path}: no such file") from None
    except IsADirectoryError:
        example = "device.toml" if what == "device file" else "case_M.toml"
        raise ScenarioError(f"{where}{path}: is a folder, not a {what} (give a .toml file, "
                            f"e.g. scenarios/{example})") from None
    except OSError as exc:
        raise ScenarioError(f"{where}{path}: cannot read the {what} ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise ScenarioError(f"{where}{path}: not UTF-8 text (byte {exc.start}, line {line}: "
                            f"{raw[exc.start:exc.start + 1]!r}); a TOML {what} must be "
                            "saved as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}{path}: not valid TOML: {exc}") from None


def _typed(value, kind: str, where: str, unit: str = ""):
    """Check the TOML type of a value; ``where`` is ``"<file>: <section>.<key>"``."""
    if kind == "real":
        if isinstance(value, bool) or not isinstance(value, Real):
            raise ScenarioError(f"{where} = {value!r}: must be a number"
                                + (f" [{unit}]" if unit else ""))
        return float(value)
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, Integral):
            raise ScenarioError(f"{where} = {value!r}: must be an integer")
        return int(value)
    if not isinstance(value, str):
        raise ScenarioError(f"{where} = {value!r}: must be a string")
    return value


def _unknown(where: str, key: str, allowed) -> ScenarioError:
    return ScenarioError(f"{where}: unknown key {key!r}; allowed: {', '.join(allowed)}")


def _device_sections(data: dict, path: Path, merged: dict) -> None:
    """Merge the device sections of one file into ``merged[section][key] = (value, path)``."""
    for section in DEVICE_KEYS:
        if section not in data:
            continue
        table = data[section]
        if not isinstance(table, dict):
            raise ScenarioError(f"{path}: {section} = {table!r}: must be a table [{section}]")
        keys = DEVICE_KEYS[section][2]
        for key, value in table.items():
            if key not in keys:
                raise _unknown(f"{path}: [{section}]", key, keys)
            merged.setdefault(section, {})[key] = (value, path)


def _reraise(exc: FieldValueError, section: str, values: dict) -> ScenarioError:
    """Turn a dataclass validation error into a ScenarioError naming the TOML key."""
    for key, spec in DEVICE_KEYS[section][2].items():
        if spec.field != exc.field:
            continue
        if key not in values:
            return ScenarioError(f"{section}.{key} (default): {exc}")
        value, path = values[key]
        if spec.from_si is _identity:
            return ScenarioError(f"{path}: {section}.{key} = {value!r}: must be {exc.allowed}")
        return ScenarioError(f"{path}: {section}.{key} = {value!r}: {exc}")
    files = sorted({str(p) for _, p in values.values()})
    return ScenarioError(f"{', '.join(files) or 'defaults'}: [{section}]: {exc}")


def _build_device(merged: dict, files: str) -> Device:
    parts = {}
    for section, (cls, attribute, keys) in DEVICE_KEYS.items():
        values = merged.get(section, {})
        kwargs = {}
        for key, (value, path) in values.items():
            spec = keys[key]
            typed = _typed(value, spec.kind, f"{path}: {section}.{key}", spec.unit)
            kwargs[spec.field] = spec.to_si(typed) if spec.kind == "real" else typed
        required = {f.name for f in fields(cls)
                    if f.default is MISSING and f.default_factory is MISSING}
        missing = [key for key, spec in keys.items()
                   if spec.field in required and spec.field not in kwargs]
        if missing:
            raise ScenarioError(f"{files}: [{section}] is missing required key(s) "
                                f"{', '.join(missing)}")
        try:
            parts[attribute] = cls(**kwargs)
        except FieldValueError as exc:
            raise _reraise(exc, section, values) from None
    try:
        return Device(**parts)
    except FieldValueError as exc:
        raise ScenarioError(f"{files}: {exc}") from None


def _build_case(table, path: Path, water: Water) -> Case:
    if not isinstance(table, dict):
        raise ScenarioError(f"{path}: case = {table!r}: must be a table [case]")
    for key in table:
        if key not in CASE_KEYS:
            raise _unknown(f"{path}: [case]", key, CASE_KEYS)
    for key in _REQUIRED_CASE_KEYS:
        if key not in table:
            raise ScenarioError(f"{path}: [case] is missing required key {key!r} "
                                f"({CASE_KEYS[key]})")
    where = f"{path}: case."
    name = _typed(table["name"], "str", where + "name")
    bag_volume_l = _typed(table["bag_volume_L"], "real", where + "bag_volume_L", "L")
    tanks = _typed(table["tanks"], "str", where + "tanks")
    match = _TANKS.match(tanks)
    if match is None:
        raise ScenarioError(f'{where}tanks = {tanks!r}: must be "n1+n2" with integers n1, n2 >= 0')
    pto_tubes = _typed(table["pto_tubes"], "int", where + "pto_tubes")
    pressure_m = None
    if "pressure_table_m" in table:
        pressure_m = _typed(table["pressure_table_m"], "real", where + "pressure_table_m", "m")
    branch = _typed(table["branch"], "str", where + "branch") if "branch" in table else None
    try:
        return Case(
            name=name,
            bag_volume=_litre_to_m3(bag_volume_l),
            tanks_v1=int(match.group(1)),
            tanks_v2=int(match.group(2)),
            pto_tubes=pto_tubes,
            pressure_table=None if pressure_m is None else pressure_m * water.rho_g,
            branch=branch,
        )
    except FieldValueError as exc:
        key, value = {
            "bag_volume": ("bag_volume_L", bag_volume_l),
            "tanks_v1": ("tanks", tanks),
            "tanks_v2": ("tanks", tanks),
            "pressure_table": ("pressure_table_m", pressure_m),
        }.get(exc.field, (exc.field, exc.value))
        if exc.field in ("bag_volume", "pressure_table"):  # file units differ from SI
            raise ScenarioError(f"{where}{key} = {value!r}: {exc}") from None
        if exc.field == "name":  # the value may be long: shown once, shortened
            shown = repr(value if len(value) <= 24 else value[:20] + "...")
            raise ScenarioError(f"{where}name = {shown}: must be {exc.allowed}") from None
        raise ScenarioError(f"{where}{key} = {value!r}: must be {exc.allowed} ({exc})") from None


def _check_mass(device: Device, case: Case, merged: dict, files: str) -> None:
    """The float must carry the device (`Device.mass_range`): else no equilibrium exists."""
    low, high = device.mass_range(case.bag_volume)
    total = device.float_body.mass + device.cylinder.mass
    if low < total < high:
        return
    where = []
    for section, mass in (("float", device.float_body.mass), ("cylinder", device.cylinder.mass)):
        _, source = merged.get(section, {}).get("mass_kg", (None, None))
        where.append(f"{section}.mass_kg = {mass:g} "
                     + (f"in {source}" if source is not None else "(default)"))
    raise ScenarioError(
        f"{files}: float.mass_kg + cylinder.mass_kg = {total:g} kg ({'; '.join(where)}): must "
        f"be in {low:.1f}..{high:.1f} kg for case.bag_volume_L = {case.bag_volume * 1e3:g} "
        "(Archimedes: the device's mass is the water it displaces, with the float's water line "
        f"on its cone, draught between 0 and cone_height_m = {device.float_body.cone_height:g})")


def load_device(path: str | Path) -> Device:
    """Load a device file (sections [water], [float], [bag], [cylinder], [air], [pto]).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    Device

    Raises
    ------
    ScenarioError
        Unknown section or key, wrong type, missing required key, value out of range.
    """
    path = Path(path)
    data = _read_toml(path, "device file")
    for key, value in data.items():
        if key not in DEVICE_KEYS:
            raise ScenarioError(f"{path}: unknown top-level key or section {key!r} in a device "
                                f"file; allowed: {', '.join(DEVICE_KEYS)}")
    merged: dict = {}
    _device_sections(data, path, merged)
    return _build_device(merged, str(path))


def load_scenario(path: str | Path) -> Scenario:
    """Load a case file and the device file it names.

    Parameters
    ----------
    path : str or Path
        The case file. Its optional top-level key ``device`` names the device file (relative
        to the case file); its own device sections override that file key by key.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        With the file, the key path (e.g. ``case.bag_volume_L``), the value and the allowed
        range; also for unknown sections or keys and wrong types.
    """
    path = Path(path)
    data = _read_toml(path)
    if not data:
        what = "is empty" if not path.read_bytes().strip() else "has no TOML keys (comments only)"
        raise ScenarioError(f"{path}: the file {what}; a scenario needs a "
                            f"[case] section ({', '.join(_REQUIRED_CASE_KEYS)}) and a device: "
                            'device = "device.toml" and/or the device sections')
    allowed_top = ["device", *DEVICE_KEYS, "case", "scale", *EXTRA_SECTIONS]
    for key in data:
        if key not in allowed_top:
            raise ScenarioError(f"{path}: unknown top-level key or section {key!r}; "
                                f"allowed: {', '.join(allowed_top)}")
    if "case" not in data:
        raise ScenarioError(f"{path}: no [case] section (a scenario needs one, with "
                            f"{', '.join(_REQUIRED_CASE_KEYS)}; a device file is read with "
                            "load_device)")
    merged: dict = {}
    files = str(path)
    if "device" in data:
        device_ref = _typed(data["device"], "str", f"{path}: device")
        device_path = (path.parent / device_ref)
        if not device_path.exists():
            raise ScenarioError(
                f"{path}: device = {device_ref!r}: {device_path}: no such file (a device path "
                f"is relative to the folder of the scenario file, {path.parent}; copy the "
                "device file along with the scenario or give its absolute path)")
        device_data = _read_toml(device_path, "device file",
                                 named_by=f"{path}: device = {device_ref!r}")
        for key in device_data:
            if key not in DEVICE_KEYS:
                raise ScenarioError(f"{device_path}: unknown top-level key or section {key!r} "
                                    f"in a device file; allowed: {', '.join(DEVICE_KEYS)}")
        _device_sections(device_data, device_path, merged)
        files = f"{path} (device {device_path})"
    _device_sections(data, path, merged)
    device = _build_device(merged, files)
    case = _build_case(data["case"], path, device.water)
    _check_mass(device, case, merged, files)
    extras = {}
    for section in EXTRA_SECTIONS:
        if section in data:
            if not isinstance(data[section], dict):
                raise ScenarioError(f"{path}: {section} = {data[section]!r}: must be a table")
            extras[section] = data[section]
    scenario = Scenario(name=case.name, device=device, case=case, path=path, extras=extras)
    if "scale" not in data:
        return scenario
    try:
        spec = parse_scale(data["scale"], str(path))
        if spec.applied:  # written by bagwec scale: the values are the prototype's
            return replace(scenario, scale=spec)
        proto_device, proto_case = scale_device_case(device, case, spec)
    except ScaleError as exc:
        raise ScenarioError(str(exc) if str(exc).startswith(str(path))
                            else f"{path}: {exc}") from None
    except FieldValueError as exc:
        raise ScenarioError(f"{path}: [scale] factor {spec.factor:g}: the scaled device is "
                            f"not valid: {exc}") from None
    return Scenario(name=proto_case.name, device=proto_device, case=proto_case, path=path,
                    extras=extras, scale=spec, model=scenario)


# --- writing ----------------------------------------------------------------------------

def _file_value(si_value: float, spec: _Key) -> float:
    """The shortest decimal file value that converts back to exactly ``si_value``."""
    guess = spec.from_si(si_value)
    if spec.to_si(guess) == si_value:
        candidates = [guess]
    else:
        candidates = []
        below = above = guess
        for _ in range(8):
            below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
            candidates += [c for c in (below, above) if spec.to_si(c) == si_value]
        candidates = candidates or [guess]
    best = candidates[0]
    for digits in range(1, 18):
        short = float(f"{best:.{digits}g}")
        if spec.to_si(short) == si_value:
            return short
    return best


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def dump_device_toml(device: Device, header: str = "") -> str:
    """Write a device as the text of a device file that `load_device` reads back exactly.

    Parameters
    ----------
    device : Device
        The device.
    header : str, optional
        Comment lines written at the top (``#`` added where missing).

    Returns
    -------
    str
        TOML text with all keys of all device sections.
    """
    lines = []
    for line in header.splitlines():
        lines.append(line if line.startswith("#") else f"# {line}".rstrip())
    for section, (_cls, attribute, keys) in DEVICE_KEYS.items():
        if lines:
            lines.append("")
        lines.append(f"[{section}]")
        part = getattr(device, attribute)
        for key, spec in keys.items():
            value = getattr(part, spec.field)
            if value is None:  # an optional key left at its default
                continue
            if spec.kind == "real":
                value = _file_value(value, spec)
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"
