"""``bagwec scale``: write the Froude-scaled prototype of a scenario as a scenario file.

`write_scaled_scenario` loads a model-scale scenario, scales it (`bagwec.config.scaling`,
eq. 6 with the model's own statics pressure, so that the prototype is exactly similar),
and writes a self-contained file: every device key and the ``[case]`` at full scale, the
source's ``[sea]`` and ``[run]`` with their lengths x S and times x S^0.5, a ``[run]
database`` next to it (the Froude-scaled database, copied from the cache), and a
``[scale]`` section with ``applied = true`` (nothing is scaled again when it is loaded; it
sets the Froude-scaled defaults). A comment at the top says where the values came from.
"""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

from bagwec.config.paths import writable_file
from bagwec.config.runspec import RUN_KEYS, SEA_KEYS, froude_default
from bagwec.config.scaling import ScaleSpec, scale_device_case
from bagwec.config.scenario import (
    Scenario,
    ScenarioError,
    dump_device_toml,
    load_scenario,
)

__all__ = ["write_scaled_scenario"]


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def _scaled_section(table: dict, keys: dict, size: float) -> dict:
    """A [sea] / [run] table with its lengths x S and times x S^0.5 (lists element-wise)."""
    out = {}
    for key, value in table.items():
        unit = keys[key][3] if key in keys else ""
        if isinstance(value, list):
            out[key] = [froude_default(v, unit, size) if unit in ("m", "s") else v
                        for v in value]
        elif unit in ("m", "s") and not isinstance(value, bool):
            out[key] = froude_default(value, unit, size)
        else:
            out[key] = value
    return out


def write_scaled_scenario(source, out, *, factor: float, water: str = "sea",
                          air_volumes: str = "eq6") -> dict:
    """Write the prototype of a model-scale scenario (module docstring).

    Parameters
    ----------
    source : path
        A model-scale scenario file (no ``[scale]`` section).
    out : path
        The scenario file to write (``.toml``); the database goes next to it as
        ``hydro_<case>.nc``.
    factor, water, air_volumes
        The ``[scale]`` keys (`bagwec.config.scaling.ScaleSpec`).

    Returns
    -------
    dict
        ``scenario`` (the file written), ``database`` (its database file), ``case``,
        ``p_prototype_m`` (eq. 6's pressure [m of prototype water]).

    Raises
    ------
    ScenarioError
        A source with a [scale] section, a bad [scale] value, an output that cannot be
        written (checked before any work).
    """
    from bagwec.workflow.case import assemble

    out = writable_file(out, "--out")
    model = load_scenario(source)
    if model.scale is not None:
        raise ScenarioError(f"{source}: has a [scale] section: give the model-scale scenario")
    spec = ScaleSpec(factor=factor, water=water, air_volumes=air_volumes)
    p_head = None
    if model.case.inflated:
        eq = assemble(model).equilibrium  # eq. 6 with the model's own mean pressure: exact
        p_head = eq.pressure / model.device.water.rho_g * spec.factor
        spec = replace(spec, p_prototype_m=p_head)
    device, case = scale_device_case(model.device, model.case, spec)
    size = spec.factor
    extras = {name: _scaled_section(model.extras[name], keys, size)
              for name, keys in (("sea", SEA_KEYS), ("run", RUN_KEYS)) if name in model.extras}
    extras.get("run", {}).pop("database", None)  # the model's database: scaled below
    proto = Scenario(name=case.name, device=device, case=case, path=Path(source),
                     extras=extras, scale=spec, model=model)
    record = assemble(proto).database
    db_path = out.parent / f"hydro_{case.name}.nc"
    shutil.copyfile(record.path, db_path)

    header = (f"Written by `bagwec scale {source} --factor {size:g} --water {water} "
              f"--air-volumes {air_volumes}`:\nthe Froude-scaled prototype (1:{size:g}, "
              f"{water} water) of case {model.name} of {source}\n(bagwec.config.scaling: "
              "lengths x S, times x S^0.5, masses x r S^3, PTO resistance x r S^-1.5, air "
              f"volumes by {'paper eq. 6' if air_volumes == 'eq6' else 'S^3 alone'}"
              + (f" with P_prototype = {p_head!r} m of water" if p_head is not None else "")
              + f").\nDatabase: {db_path.name}, {record.description}.")
    lines = [dump_device_toml(device, header=header).rstrip("\n"), "", "[case]",
             f"name = {_toml(case.name)}",
             f"bag_volume_L = {_toml(case.bag_volume * 1e3)}",
             f'tanks = "{case.tanks_v1}+{case.tanks_v2}"',
             f"pto_tubes = {case.pto_tubes}"]
    if case.pressure_table is not None:
        lines.append(f"pressure_table_m = {_toml(case.pressure_table / device.water.rho_g)}")
    if case.branch is not None:
        lines.append(f"branch = {_toml(case.branch)}")
    lines += ["", "[scale]", f"factor = {_toml(size)}", f"water = {_toml(water)}",
              f"air_volumes = {_toml(air_volumes)}"]
    if p_head is not None:
        lines.append(f"p_prototype_m = {_toml(p_head)}")
    lines.append("applied = true")
    for name in ("sea", "run"):
        table = dict(extras.get(name, {}))
        if name == "run":
            table["database"] = db_path.name
        if table:
            lines += ["", f"[{name}]"] + [f"{k} = {_toml(v)}" for k, v in table.items()]
    out.write_text("\n".join(lines) + "\n")
    load_scenario(out)  # the file written reads back
    return {"scenario": str(out), "database": str(db_path), "case": case.name,
            "p_prototype_m": p_head}
