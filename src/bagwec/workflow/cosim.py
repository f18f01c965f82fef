"""``bagwec export-ssp``: the case's WEC FMU and a controller FMU in one SSP (issue 16).

`export_ssp_case` exports the case's FMU (`bagwec.workflow.export.export_case`), the
controller FMU (`bagwec.fmu.controller.export_controller_fmu`) with the strategy's
parameters relative to the WEC FMU's ``pto_conductance`` (the case's conductance g_nom),
and writes the SSP (`bagwec.fmu.ssp.write_ssp`). Strategy parameters (the causal law of
issue 16, shared with `bagwec.timedomain.control`):

- ``constant``: g = g_on always (hold 0);
- ``latching``: g_special = 0 for ``hold_s`` after each reversal of p1 - p2;
- ``declutching``: g_special = g_max for ``hold_s`` (the design's free_s).

Ranges: g_on in (0, g_max] [m3/(s Pa)]; hold_s in [0, 2 T] [s] (T the wave period, Tp of a
JONSWAP sea); control_interval_s in (0, T/10] [s]; g_max > 0 (default: the whole tube
bank open, `bagwec.workflow.control.default_g_max`, as ``bagwec control``). g_on defaults
to the best constant conductance of the linear model at the wave's period, clipped to
g_max (`bagwec.workflow.control.best_constant_conductance`, as ``bagwec control``).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from bagwec.config.paths import writable_file
from bagwec.workflow.case import CaseAssembly

__all__ = ["STRATEGIES", "SspExport", "export_ssp_case", "DEFAULT_CONTROL_INTERVAL_S"]

STRATEGIES = ("constant", "latching", "declutching")
#: The control interval at model scale [s] (times sqrt(S) for a [scale] scenario).
DEFAULT_CONTROL_INTERVAL_S = 0.01


@dataclass(frozen=True)
class SspExport:
    """What `export_ssp_case` wrote."""

    path: Path
    strategy: str
    g_on_m3_per_s_Pa: float
    g_special_m3_per_s_Pa: float
    g_nominal_m3_per_s_Pa: float
    g_max_m3_per_s_Pa: float
    hold_s: float
    control_interval_s: float
    duration_s: float
    controller_parameters: dict
    ssp_bytes: int


def _positive(name: str, value, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: must be > 0 [{unit}]")
    return float(value)


def export_ssp_case(case: CaseAssembly, path, *, sea, strategy: str, duration: float,
                    g_on: float | None = None, hold_s: float = 0.0,
                    control_interval_s: float | None = None, g_max: float | None = None,
                    platforms=("linux64",), optimisation: str = "-O2",
                    force: bool = False) -> SspExport:
    """Write the SSP of the case's WEC FMU controlled by the strategy at ``path``.

    Parameters
    ----------
    case : CaseAssembly
    path : path
        The .ssp (checked first, `bagwec.config.paths.writable_file`).
    sea : bagwec.config.runspec.SeaState
        Regular or JONSWAP.
    strategy : {"constant", "latching", "declutching"}
    duration : float
        stopTime of the SSP's default experiment [s].
    g_on, hold_s, control_interval_s, g_max
        See the module docstring (option names ``--g-on``, ``--hold``,
        ``--control-interval``, ``--g-max``).
    platforms, optimisation, force
        As `bagwec.workflow.export.export_case` (both FMUs get the platforms).
    """
    from bagwec.fmu.controller import export_controller_fmu
    from bagwec.fmu.ssp import write_ssp
    from bagwec.workflow.control import best_constant_conductance, default_g_max
    from bagwec.workflow.export import export_case

    if strategy not in STRATEGIES:
        raise ValueError(f"--strategy = {strategy!r}: must be one of {', '.join(STRATEGIES)}")
    if sea.kind not in ("regular", "jonswap"):
        raise ValueError(f"sea kind {sea.kind!r}: the SSP needs a regular or JONSWAP sea")
    writable_file(path, "-o")
    duration = _positive("--duration", duration, "s")
    period = sea.period if sea.kind == "regular" else sea.tp
    scale = case.scenario.length_scale
    g_max = default_g_max(case) if g_max is None else _positive("--g-max", g_max,
                                                                "m3/(s Pa)")
    if control_interval_s is None:
        control_interval_s = DEFAULT_CONTROL_INTERVAL_S * math.sqrt(scale)
    dt = _positive("--control-interval", control_interval_s, "s")
    if dt > period / 10:
        raise ValueError(f"--control-interval = {dt!r}: must be in (0, T/10 = "
                         f"{period / 10:.6g}] [s] (T = {period:g} s the wave period)")
    if strategy == "constant" and hold_s not in (None, 0, 0.0):
        raise ValueError(f"--hold = {hold_s!r}: the constant strategy has no hold time "
                         "(give 0 or drop it)")
    hold = 0.0 if hold_s is None else float(hold_s)
    if not (math.isfinite(hold) and 0.0 <= hold <= 2 * period):
        raise ValueError(f"--hold = {hold_s!r}: must be in [0, 2 T = {2 * period:.6g}] [s] "
                         f"(T = {period:g} s the wave period)")
    if g_on is None:
        if case.linear is None:
            raise ValueError(f"--g-on: required with --hydro {case.hydro} (the default, the "
                             "best constant conductance, needs the linear model of a BEM "
                             "database)")
        g_on = best_constant_conductance(case, period, g_max)
    elif isinstance(g_on, bool) or not isinstance(g_on, (int, float)) \
            or not (math.isfinite(g_on) and 0 < g_on <= g_max):
        raise ValueError(f"--g-on = {g_on!r}: must be in (0, g_max = {g_max:.6g}] [m3/(s Pa)]")
    g_special = {"constant": float(g_on), "latching": 0.0, "declutching": g_max}[strategy]
    g_nom = float(case.nonlinear.defaults["pto_conductance"])
    if not g_nom > 0:
        raise ValueError(f"case {case.name}: PTO conductance {g_nom!r}: the controller's "
                         "values are relative to it, it must be > 0")
    params = {"on_control": float(g_on) / g_nom, "special_control": g_special / g_nom,
              "hold_time": hold, "sample_interval": dt}
    with tempfile.TemporaryDirectory(prefix="bagwec_ssp_") as tmp:
        tmp = Path(tmp)
        wec = export_case(case, tmp / "wec.fmu", optimisation=optimisation, force=force,
                          platforms=platforms)
        ctrl = export_controller_fmu(tmp / "controller.fmu", platforms=platforms,
                                     optimisation=optimisation, **params)
        out = write_ssp(path, wec.path, ctrl.path, sea=sea, duration=duration)
    return SspExport(path=Path(out), strategy=strategy, g_on_m3_per_s_Pa=float(g_on),
                     g_special_m3_per_s_Pa=g_special, g_nominal_m3_per_s_Pa=g_nom,
                     g_max_m3_per_s_Pa=g_max, hold_s=hold, control_interval_s=dt,
                     duration_s=duration, controller_parameters=params,
                     ssp_bytes=Path(out).stat().st_size)
