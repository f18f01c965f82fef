"""The calibration family: every device that fits the paper's data, over the assumed dimensions.

The paper gives neither the cylinder radius, the cone height, the float's centre of gravity,
the pipe radius nor the pipe/hose air volume; `scripts/calibrate.py` fits the cone
half-angle, the pipe length and the cylinder height (`FITTED_PARAMETERS`) to Tables 1-2 with
them assumed. The family turns the assumption into a band:

1. sample the assumed dimensions (`bagwec.statics.calibration.ASSUMED_DIMENSIONS`) with a
   scrambled, seeded Sobol sequence (`sample_dimensions`);
2. refit the three parameters per sample (`bagwec.statics.calibration.fit_tables`; start:
   the reference device, cylinder height at the reference cylinder volume);
3. keep the sample (a *member*) if all six table pressures are within `TABLE_TOLERANCE_M`
   (1 mm of water), its deflated heave natural period (`bagwec.hydro.bem.
   deflated_natural_period`, the same small BEM as the calibration) is within
   `PERIOD_TOLERANCE_S` (0.02 s) of the paper's MEASURED 1.19 s (the paper's own model
   predicted 1.17 s; the measurement is the data), and every case file's declared branch of
   the S trajectory holds (`screen_sample`);
4. evaluate every member with `bagwec.workflow.comparison.paper_comparison` on coarse BEM
   databases (`COARSE_BEM`, cached under ``<cache>/hydro/family``) with the Haskind
   excitation of `bagwec.hydro.bem.load_or_compute` (`evaluate_device`).

The reference device (scenarios/device.toml) is member 0; it is also evaluated on the
committed reference databases, which measures the coarse BEM's error
(``default.coarse_minus_full`` of the family file). Each member keeps its whole device, so
the family can be re-evaluated under another criterion (`load_family`, `Member.device`).

5. one more criterion from the paper (`add_fixed_float`, ``--fixed-float`` of the script):
   figure 8, the float fixed with the bag top 1 m below the water line (tanks 1+3, 9 tubes):
   as the bag deflates, the cylinder's heave natural period first rises to a maximum and
   then falls (`bagwec.frequency.fixed_float.natural_period_curve`, `rises_then_falls`).
   The paper's text gives no values of that curve (its figure is missing), so the criterion
   is its shape; its largest period is recorded per member for the ranges.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bagwec.config import paths
from bagwec.config.device import PTO, AirSystem, Bag, Cylinder, Device, FloatBody, Water
from bagwec.config.scenario import load_scenario
from bagwec.frequency import fixed_float
from bagwec.statics import calibration
from bagwec.workflow import comparison
from bagwec.workflow.case import assemble

__all__ = ["FIXED_FLOAT_POINTS", "fixed_float_criterion", "add_fixed_float",
           "TABLE_TOLERANCE_M", "PERIOD_TARGET_S", "PERIOD_TOLERANCE_S", "COARSE_BEM",
           "QUICK_BEM", "CAPTURE_CURVES", "Screened", "Member", "Family", "sample_dimensions",
           "screen_sample", "family_cases", "evaluate_device", "device_to_dict",
           "device_from_dict", "run_family", "load_family"]

TABLE_TOLERANCE_M = 1e-3  # [m of water] every table pressure
PERIOD_TARGET_S = 1.19  # [s] the paper's measured deflated heave natural period
PERIOD_TOLERANCE_S = 0.02  # [s]
#: BEM of a member: 20 frequencies over the band of the comparison's periods 0.6-3 s
#: (2.09-10.5 rad/s) plus A_inf, a coarser mesh: 24 sectors, 0.08 m panels, one panel per
#: bag element (864 hull faces for case M against 3360; error against the full databases
#: measured for the reference device: ``default.coarse_minus_full`` of the family file).
COARSE_BEM = {"omegas": tuple(float(w) for w in np.round(np.linspace(2.0, 11.0, 20), 6)),
              "n_sectors": 24, "panel_size": 0.08, "panels_per_element": 1}
#: The shortened run (tests): 8 frequencies, a very coarse mesh.
QUICK_BEM = {"omegas": tuple(float(w) for w in np.round(np.linspace(2.0, 11.0, 8), 6)),
             "n_sectors": 16, "panel_size": 0.1, "panels_per_element": 1}
#: The capture-width curves of the family figure (paper figures 11 and 13): name ->
#: (where in `comparison.Comparison`, index).
CAPTURE_CURVES = {"M 1+3 optimal": ("fig2", 0), "M 1+6 optimal": ("fig2", 1),
                  "M 6+3 optimal": ("fig2", 2),
                  "M1 constant": ("fig3", 0, 0), "M2 constant": ("fig3", 1, 0),
                  "M3 constant": ("fig3", 2, 0),
                  "M1 optimal": ("fig3", 0, 1), "M2 optimal": ("fig3", 1, 1),
                  "M3 optimal": ("fig3", 2, 1)}


def sample_dimensions(n: int, seed: int, *, start: int = 0) -> list[dict]:
    """Samples ``start .. start + n - 1`` of the assumed dimensions [SI], name -> value.

    A scrambled Sobol sequence (`scipy.stats.qmc.Sobol`, seeded), mapped linearly onto the
    ranges of `ASSUMED_DIMENSIONS`; the sequence can be extended (``start``) without
    repeating a point.
    """
    from scipy.stats import qmc

    if n < 0 or start < 0:
        raise ValueError(f"n = {n!r}, start = {start!r}: must be >= 0")
    dims = calibration.ASSUMED_DIMENSIONS
    sobol = qmc.Sobol(d=len(dims), scramble=True, seed=seed)
    if start:
        sobol.fast_forward(start)
    unit = sobol.random(n) if n else np.zeros((0, len(dims)))
    low = np.array([d.low for d in dims])
    high = np.array([d.high for d in dims])
    values = low + unit * (high - low)
    return [{d.name: float(v) for d, v in zip(dims, row)} for row in values]


@dataclass(frozen=True)
class Screened:
    """One sample after the table fit and the period check.

    ``accepted`` False: ``reason`` is "table fit", "period", "branch" or "statics" and
    ``message`` says what failed.
    """

    sampled: dict | None  # assumed dimensions [SI]; None for the reference device
    accepted: bool
    reason: str
    message: str
    device: Device | None
    fitted: dict  # FITTED_PARAMETERS [SI]
    residuals_mm: list  # per table case [mm of water]
    deflated_period_s: float | None


def _case_files(scenarios_dir: Path) -> dict:
    return {name: Path(scenarios_dir) / ("deflated.toml" if name == "deflated"
                                         else f"case_{name}.toml")
            for name in comparison.PAPER_CASES}


def screen_sample(base: Device, sampled: dict | None, scenarios_dir: Path, *,
                  period: Callable | None = None) -> Screened:
    """Refit the tables with the sampled dimensions and check the member criteria.

    Parameters
    ----------
    base : Device
        The reference device (start of the fit).
    sampled : dict or None
        Assumed dimensions [SI] (keys of `calibration.PARAMETERS`); None: ``base`` as it is
        (no refit: the reference member).
    scenarios_dir : Path
        Folder of the case files (their cases and declared branches).
    period : callable, optional
        ``period(device)`` -> deflated heave natural period [s]; default
        `bagwec.hydro.bem.deflated_natural_period`.
    """
    from bagwec.hydro import bem
    from bagwec.statics.trajectory import solve_case

    if period is None:
        def period(device):
            return bem.deflated_natural_period(device)[0]

    def rejected(reason, message, device=None, fitted=None, residuals=(), t=None):
        return Screened(sampled, False, reason, message, device, fitted or {},
                        [float(r) * 1e3 for r in residuals], t)

    try:
        if sampled is None:
            device = base
            residuals = calibration.table_residuals(device)
        else:
            start = dict(sampled)
            start["cylinder_height"] = calibration.cylinder_height_for_volume(
                base.cylinder.volume, sampled.get("cylinder_radius", base.cylinder.radius))
            fit = calibration.fit_tables(calibration.with_parameters(base, **start),
                                         free=calibration.FITTED_PARAMETERS)
            device, residuals = fit.device, fit.residuals_m
    except (ValueError, RuntimeError) as exc:
        return rejected("statics", f"table fit failed: {exc}")
    fitted = {p: float(getattr(getattr(device, calibration.PARAMETERS[p][0]),
                               calibration.PARAMETERS[p][1]))
              for p in calibration.FITTED_PARAMETERS}
    worst = float(np.max(np.abs(residuals)))
    if not worst <= TABLE_TOLERANCE_M:
        return rejected("table fit", f"max |P_model - P_table| = {worst * 1e3:.3f} mm > "
                        f"{TABLE_TOLERANCE_M * 1e3:g} mm of water", device, fitted, residuals)
    for name, path in _case_files(scenarios_dir).items():
        scenario = load_scenario(path)
        try:
            solve_case(device, scenario.case, where=name)
        except ValueError as exc:
            reason = "branch" if type(exc).__name__ == "BranchMismatchError" else "statics"
            return rejected(reason, f"case {name}: {exc}", device, fitted, residuals)
    try:
        t = float(period(device))
    except ValueError as exc:
        return rejected("period", f"deflated period: {exc}", device, fitted, residuals)
    if not abs(t - PERIOD_TARGET_S) <= PERIOD_TOLERANCE_S:
        return rejected("period", f"deflated heave natural period {t:.4f} s outside "
                        f"{PERIOD_TARGET_S} +- {PERIOD_TOLERANCE_S} s", device, fitted,
                        residuals, t)
    return Screened(sampled, True, "", "", device, fitted, [float(r) * 1e3 for r in residuals],
                    t)


def family_cases(device: Device, scenarios_dir: Path, *, bem_options: dict | None = None,
                 cache_dir: Path | None = None, database_dir: Path | None = None) -> Callable:
    """``case(name)`` for `comparison.paper_comparison`: the case files with ``device``.

    Databases: ``database_dir/hydro_<name>.nc`` if given (the reference databases), else
    `bagwec.hydro.bem.load_or_compute` with ``bem_options`` (default `COARSE_BEM`) cached in
    ``cache_dir`` (default ``<cache>/hydro/family``): the Haskind excitation either way.
    """
    from bagwec.hydro import bem

    options = dict(COARSE_BEM if bem_options is None else bem_options)
    options["omegas"] = np.asarray(options["omegas"], dtype=float)
    folder = Path(cache_dir) if cache_dir is not None else paths.cache_dir("hydro") / "family"
    files = _case_files(scenarios_dir)
    cases = {}

    def case(name):
        if name not in cases:
            scenario = dataclasses.replace(load_scenario(files[name]), device=device)
            if database_dir is not None:
                path = Path(database_dir) / f"hydro_{name}.nc"
            else:
                eq = assemble(scenario, hydro="strip").equilibrium
                ds = bem.load_or_compute(eq, cache_dir=folder, progress=False, **options)
                path = Path(ds.attrs["database_path"])
            cases[name] = assemble(scenario, database=path)
        return cases[name]

    return case


def _curves(result: comparison.Comparison) -> dict:
    out = {}
    for name, where in CAPTURE_CURVES.items():
        item = getattr(result, where[0])[where[1]]
        ds = item[where[2]] if len(where) == 3 else item
        order = np.argsort(ds["period"].values)
        out[name] = (ds["period"].values[order], ds["capture_width"].values[order])
    return out


def evaluate_device(device: Device, scenarios_dir: Path, periods=comparison.PERIODS,
                    **case_options) -> tuple[dict, dict]:
    """The paper-comparison quantities of one device, and its capture-width curves.

    Returns
    -------
    quantities : dict
        `comparison.Comparison.quantities`.
    curves : dict
        name of `CAPTURE_CURVES` -> (period [s], capture width [m]), periods increasing.
    """
    case = family_cases(device, scenarios_dir, **case_options)
    result = comparison.paper_comparison(case, periods, out=lambda *_: None)
    return result.quantities, _curves(result)


# --- the family file ---------------------------------------------------------------------

_SECTIONS = (("water", Water), ("float_body", FloatBody), ("bag", Bag), ("cylinder", Cylinder),
             ("air", AirSystem), ("pto", PTO))


def device_to_dict(device: Device) -> dict:
    """The device's fields, section by section, SI (`device_from_dict` reads it back)."""
    return dataclasses.asdict(device)


def device_from_dict(data: dict) -> Device:
    """The `Device` of `device_to_dict` (the dataclasses' own checks apply)."""
    return Device(**{name: cls(**data[name]) for name, cls in _SECTIONS})


@dataclass(frozen=True)
class Member:
    """One member of a loaded family (`load_family`)."""

    index: int
    sampled: dict | None  # assumed dimensions [SI], None for the reference device
    fitted: dict  # FITTED_PARAMETERS [SI]
    residuals_mm: list
    deflated_period_s: float
    quantities: dict
    device: Device


@dataclass(frozen=True)
class Family:
    """A loaded family file: the members (member 0 the reference device) and the raw JSON."""

    members: tuple
    data: dict

    def values(self, quantity: str) -> list:
        """``quantity`` of every member (`comparison.Comparison.quantities` keys)."""
        return [m.quantities.get(quantity) for m in self.members]

    def select(self, keep: Callable) -> Family:
        """The members for which ``keep(member)`` is true (a further criterion, e.g. one
        evaluated on `Member.device`); the raw ``data`` is shared."""
        return Family(members=tuple(m for m in self.members if keep(m)), data=self.data)


def load_family(path) -> Family:
    """Read a family file written by `run_family` (scripts/calibration_family.py)."""
    import json

    data = json.loads(Path(path).read_text())
    members = tuple(Member(index=m["index"], sampled=m["sampled"], fitted=m["fitted"],
                           residuals_mm=m["residuals_mm"],
                           deflated_period_s=m["deflated_period_s"],
                           quantities=m["quantities"],
                           device=device_from_dict(m["device"]))
                    for m in data["members"])
    return Family(members=members, data=data)


def _difference(a, b):
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return None if a == b else f"{a} vs {b}"
    if a is None or b is None:
        return None if a is b else f"{a} vs {b}"
    if isinstance(a, list):
        return [x - y for x, y in zip(a, b)]
    return a - b


def run_family(members: int, seed: int, scenarios_dir: Path, *, quick: bool = False,
               max_samples: int | None = None, cache_dir: Path | None = None,
               reference_dir: Path | None = None, stream=None) -> dict:
    """Sample, screen and evaluate the family until ``members`` samples are accepted.

    Parameters
    ----------
    members : int
        Accepted sampled members wanted (the reference device comes on top), >= 1.
    seed : int
        Seed of the Sobol sequence.
    scenarios_dir : Path
        Folder of device.toml and the case files.
    quick : bool
        `QUICK_BEM` and `comparison.QUICK_PERIODS` (a shortened run).
    max_samples : int, optional
        Give up after this many samples (default 5 x ``members``).
    reference_dir : Path, optional
        Reference databases of the reference device (default the committed ones): the
        coarse BEM's error is measured against them.
    stream : file, optional
        Progress bar (tqdm) output; None: no bar.

    Returns
    -------
    dict
        The family file's content (JSON-ready).
    """
    from bagwec.config.scenario import load_device
    from bagwec.hydro import bem

    if members < 1:
        raise ValueError(f"members = {members!r}: must be >= 1")
    max_samples = 5 * members if max_samples is None else int(max_samples)
    if max_samples < members:
        raise ValueError(f"max_samples = {max_samples!r}: must be >= members = {members}")
    bem_options = QUICK_BEM if quick else COARSE_BEM
    periods = comparison.QUICK_PERIODS if quick else comparison.PERIODS
    reference_dir = bem.reference_dir() if reference_dir is None else Path(reference_dir)
    scenarios_dir = Path(scenarios_dir)
    base = load_device(scenarios_dir / "device.toml")
    options = {"bem_options": bem_options, "cache_dir": cache_dir}
    start = time.perf_counter()

    bar = None
    if stream is not None:
        from tqdm import tqdm

        bar = tqdm(total=members + 1, desc="family", unit="member", file=stream,
                   dynamic_ncols=True)

    # member 0: the reference device, coarse and full databases
    ref = screen_sample(base, None, scenarios_dir)
    if not ref.accepted:
        raise RuntimeError(f"the reference device is not a member: {ref.message}")
    q_coarse, curves_coarse = evaluate_device(base, scenarios_dir, periods, **options)
    q_full, curves_full = evaluate_device(base, scenarios_dir, periods,
                                          database_dir=reference_dir)
    accepted = [(0, ref, q_coarse, curves_coarse)]
    if bar is not None:
        bar.update(1)
    rejected = []
    index = 0
    while len(accepted) < members + 1 and index < max_samples:
        sampled = sample_dimensions(1, seed, start=index)[0]
        index += 1
        screened = screen_sample(base, sampled, scenarios_dir)
        if not screened.accepted:
            rejected.append((index, screened))
        else:
            q, curves = evaluate_device(screened.device, scenarios_dir, periods, **options)
            accepted.append((index, screened, q, curves))
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.set_postfix(samples=index, rejected=len(rejected))
    if bar is not None:
        bar.close()

    names = list(CAPTURE_CURVES)
    period_grid = curves_coarse[names[0]][0]
    bands = {}
    for name in names:
        stack = np.array([np.interp(period_grid, *a[3][name]) for a in accepted])
        bands[name] = {"min_m": np.round(stack.min(axis=0), 5).tolist(),
                       "max_m": np.round(stack.max(axis=0), 5).tolist(),
                       "default_m": np.round(stack[0], 5).tolist(),
                       "default_full_m": np.round(np.interp(period_grid,
                                                            *curves_full[name]), 5).tolist()}
    reasons: dict = {}
    for _, s in rejected:
        reasons[s.reason] = reasons.get(s.reason, 0) + 1
    return {
        "description": "calibration family (bagwec.workflow.family): assumed dimensions "
                       "sampled, Tables 1-2 refitted, members within the table and period "
                       "tolerances, paper-comparison quantities per member (coarse BEM)",
        "seed": seed, "quick": quick, "samples": index,
        "members_accepted": len(accepted) - 1, "samples_rejected": len(rejected),
        "rejected_by_reason": reasons,
        "criteria": {"table_tolerance_mm": TABLE_TOLERANCE_M * 1e3,
                     "period_target_s": PERIOD_TARGET_S,
                     "period_tolerance_s": PERIOD_TOLERANCE_S},
        "assumed_dimensions": [dataclasses.asdict(d) for d in calibration.ASSUMED_DIMENSIONS],
        "fitted_parameters": list(calibration.FITTED_PARAMETERS),
        "bem": {"omegas_rad_s": list(bem_options["omegas"]),
                **{k: v for k, v in bem_options.items() if k != "omegas"}},
        "periods_s": {"min": float(periods.min()), "max": float(periods.max()),
                      "n": int(periods.size)},
        "wall_time_s": time.perf_counter() - start,
        "default": {"quantities_coarse": q_coarse, "quantities_full": q_full,
                    "coarse_minus_full": {k: _difference(q_coarse[k], q_full.get(k))
                                          for k in q_coarse}},
        "members": [{"index": i, "sampled": s.sampled, "fitted": s.fitted,
                     "residuals_mm": s.residuals_mm, "deflated_period_s": s.deflated_period_s,
                     "quantities": q, "device": device_to_dict(s.device)}
                    for i, s, q, _ in accepted],
        "rejected": [{"index": i, "sampled": s.sampled, "reason": s.reason,
                      "message": s.message, "fitted": s.fitted, "residuals_mm": s.residuals_mm,
                      "deflated_period_s": s.deflated_period_s} for i, s in rejected],
        "capture_bands": {"period_s": np.round(period_grid, 6).tolist(),
                          "curves": bands},
    }


#: Bag volumes of the fixed-float sweep per member (8: the maximum is resolved to one point
#: of 4.4 L on case M's device; 16 points move its largest period by < 2 %, README).
FIXED_FLOAT_POINTS = 8


def fixed_float_criterion(device: Device, *, n_points: int = FIXED_FLOAT_POINTS,
                          cache_dir: Path | None = None) -> dict:
    """Paper figure 8 on one device: the cylinder's heave natural period with the float
    fixed (bag top `fixed_float.DEFAULT_TOP_DEPTH` below the water line, tanks
    `fixed_float.DEFAULT_TANKS`, `fixed_float.DEFAULT_TUBES` tubes) over a deflation of
    ``n_points`` bag volumes, and whether it first rises and then falls.

    Returns
    -------
    dict
        ``fixed_float_rises_then_falls`` (bool), ``fixed_float_max_period_s`` [s],
        ``fixed_float_max_period_pressure_m`` [m of water] (the keys join the member's
        quantities) and ``curve``: ``bag_volume_L`` [L], ``pressure_m`` [m of water],
        ``natural_period_s`` [s] per point, fullest bag first.
    """
    ds = fixed_float.natural_period_curve(device, n_points=n_points, cache_dir=cache_dir,
                                          deflated_reference=False)
    return {
        "fixed_float_rises_then_falls": bool(ds.attrs["rises_then_falls"]),
        "fixed_float_max_period_s": float(ds.attrs["max_period_s"]),
        "fixed_float_max_period_pressure_m": float(ds.attrs["max_period_pressure_m"]),
        "curve": {"bag_volume_L": np.round(ds["bag_volume"].values, 4).tolist(),
                  "pressure_m": np.round(ds["pressure"].values, 6).tolist(),
                  "natural_period_s": np.round(ds["natural_period"].values, 5).tolist()},
    }


def add_fixed_float(data: dict, *, n_points: int = FIXED_FLOAT_POINTS,
                    cache_dir: Path | None = None, stream=None) -> dict:
    """Evaluate `fixed_float_criterion` on every member of a family file's content
    (`run_family`'s dict, or the JSON read back) and add it: the three scalar results to
    each member's ``quantities``, the curve as the member's ``fixed_float``, the settings as
    ``data["fixed_float"]``. Returns ``data`` (changed in place)."""
    if n_points < 3:
        raise ValueError(f"n_points = {n_points!r}: must be >= 3 (a rise and a fall)")
    bar = None
    if stream is not None:
        from tqdm import tqdm

        bar = tqdm(total=len(data["members"]), desc="fixed float", unit="member",
                   file=stream, dynamic_ncols=True)
    start = time.perf_counter()
    for member in data["members"]:
        result = fixed_float_criterion(device_from_dict(member["device"]), n_points=n_points,
                                       cache_dir=cache_dir)
        member["fixed_float"] = result.pop("curve")
        member["quantities"].update(result)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    data["fixed_float"] = {"n_points": n_points, "top_depth_m": fixed_float.DEFAULT_TOP_DEPTH,
                           "tanks": fixed_float.DEFAULT_TANKS,
                           "tubes": fixed_float.DEFAULT_TUBES,
                           "wall_time_s": time.perf_counter() - start}
    return data
