"""The model-vs-paper comparison of the regular-wave results: one function, `paper_comparison`.

`scenarios/paper_comparison.py` (the README's paper-comparison table) and the calibration
family (`bagwec.workflow.family`, every member of it) evaluate the paper's claims here, so
the quantities have one definition:

1. cases U, M, L (Table 1): periods of the top and bottom RAO peaks and of the top/bottom
   phase shift (the bottom of the bag passes from in phase to antiphase with the top; the
   paper: "happens at decreasing period from case U to L", "most clearly seen for case U at
   1.32 s", where the float hardly moves), and the deflated heave natural period;
2. case M with V1+V2 = 1+6 and 6+3 tanks, PTO optimised at every period: the peak capture
   width as a fraction of the waterplane diameter (paper: more than 40 %), the rigid body's
   (about 40 %), the largest relative excursion cylinder - float per wave amplitude (up to 9);
3. cases M1-M3 (Table 2) with the constant PTO of the case: the number of capture-width peaks
   (paper: "generally have two peaks when constant PTO dampings are used"), with the PTO
   optimised at every period (paper: the envelope "generally has three peaks"), the main
   peak's move with the PTO damping and the case of the highest peak (paper: M2-M3);
4. the statics of case M1: its distance to the upper vertical tangent of the S trajectory
   (the fit pins M1's table pressure near it, where the bag is softest).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PERIODS", "QUICK_PERIODS", "PAPER_CASES", "SWEEP_TUBES", "Comparison",
           "paper_comparison", "peaks", "minima", "phase_shift_period", "tangent_distance"]

PERIODS = np.linspace(0.6, 3.0, 400)  # [s]
QUICK_PERIODS = np.linspace(0.6, 3.0, 60)  # [s] shortened runs
#: The case names `paper_comparison` asks its ``case`` callable for.
PAPER_CASES = ("U", "M", "L", "M1", "M2", "M3", "deflated")
#: Constant PTO dampings of the M1-M3 sweep (open tubes; fewer tubes = more damping).
SWEEP_TUBES = (3, 9, 17, 45, 100)


def peaks(period, values, rel_prominence: float = 0.05) -> list[float]:
    """Periods of the local maxima with a prominence above a fraction of the maximum."""
    from scipy.signal import find_peaks

    order = np.argsort(period)
    t, v = period[order], values[order]
    idx, _ = find_peaks(v, prominence=rel_prominence * float(np.max(v)))
    return [float(t[i]) for i in idx]


def minima(period, values) -> list[float]:
    """Periods of the interior local minima."""
    return peaks(period, -np.asarray(values) + float(np.max(values)), 0.02)


def phase_shift_period(ds) -> float | None:
    """Period where the bottom/top relative phase crosses pi/2 (in phase -> antiphase).

    Negative (minus the shortest period) if the shift lies below the range (phase < pi/2
    everywhere), None if there is no crossing and the phase is above pi/2 everywhere.
    """
    order = np.argsort(ds["period"].values)
    t = ds["period"].values[order]
    xi = ds["basis_amplitude"].values[order]
    rel = np.abs(np.angle(xi[:, 1] / xi[:, 0]))
    cross = np.nonzero((rel[:-1] - math.pi / 2) * (rel[1:] - math.pi / 2) < 0)[0]
    if cross.size == 0:
        return -float(t[0]) if rel[0] < math.pi / 2 else None  # negative: "below t[0]"
    i = cross[-1]  # the last one going to long periods, where the bodies move in phase
    f0, f1 = rel[i] - math.pi / 2, rel[i + 1] - math.pi / 2
    return float(t[i] + (t[i + 1] - t[i]) * f0 / (f0 - f1))


def tangent_distance(case) -> dict:
    """Distance of a case's mean state to the upper vertical tangent of the S trajectory.

    The upper tangent is the larger-volume zero of dP/dV (`bagwec.statics.trajectory`).
    Returns ``pressure_mm`` = (P_case - P_tangent) / (rho g) [mm of water] and
    ``volume_L`` = V_tangent - V_case [L], and the tangent's ``tangent_pressure_m`` [m of
    water] and ``tangent_volume_L`` [L].
    """
    eq = case.equilibrium
    tangent = case.trajectory.turning_points[1]
    rho_g = case.device.water.rho_g
    return {"pressure_mm": (eq.pressure - tangent.pressure) / rho_g * 1e3,
            "volume_L": (tangent.bag_volume - eq.bag_volume) * 1e3,
            "tangent_pressure_m": tangent.pressure / rho_g,
            "tangent_volume_L": tangent.bag_volume * 1e3}


def _fmt(values) -> str:
    if values is None:
        return "-"
    if isinstance(values, float):
        return f"< {-values:.3f}" if values < 0 else f"{values:.3f}"
    return ", ".join(f"{v:.3f}" for v in values) if values else "none"


@dataclass
class Comparison:
    """Result of `paper_comparison`.

    Attributes
    ----------
    rows : list of (quantity, paper, model, difference) strings
        The model-vs-paper table.
    quantities : dict
        The same quantities as numbers (periods [s], fractions [-], counts), JSON-ready.
    table1 : list of (name, Dataset, phase shift)
        Responses of U, M, L (case tanks and PTO): the figure 10 layout.
    fig2 : list of Dataset
        Case M, tanks 1+3, 1+6, 6+3, optimal PTO (figure 11).
    fig3 : list of (Dataset, Dataset)
        M1-M3, constant PTO of the case and optimal PTO (figure 13).
    """

    rows: list = field(default_factory=list)
    quantities: dict = field(default_factory=dict)
    table1: list = field(default_factory=list)
    fig2: list = field(default_factory=list)
    fig3: list = field(default_factory=list)


def paper_comparison(case: Callable, periods=PERIODS, *, out: Callable = print) -> Comparison:
    """Evaluate the paper's regular-wave claims on one device (see the module docstring).

    Parameters
    ----------
    case : callable
        ``case(name)`` -> `bagwec.workflow.case.CaseAssembly` with a BEM database for every
        name of `PAPER_CASES` ("deflated" may return None: no deflated period then). The
        callable should return the same assembly for the same name (each is used several
        times).
    periods : array_like
        Wave periods [s]; those inside the database's frequencies are evaluated.
    out : callable
        Receives the printed report line by line (``print``; a no-op to stay quiet).
    """
    from bagwec.frequency import response
    from bagwec.hydro import bem as hydro

    periods = np.asarray(periods, dtype=float)
    result = Comparison()
    rows, q = result.rows, result.quantities

    def run(name, **kw):
        database = case(name).database.dataset
        w_db = database["omega"].values
        w = 2 * math.pi / periods
        w = w[(w >= w_db.min()) & (w <= w_db.max())]
        return response.scenario_response(case(name).scenario, database, w, **kw)

    out("1. Regular-wave response, cases U, M, L (case tanks and PTO tubes)")
    out(f"{'case':5s} {'top RAO peaks [s]':22s} {'bottom RAO peaks [s]':22s} "
        f"{'phase shift [s]':16s} {'top RAO min [s]':16s} {'peak CW/D':10s}")
    table1 = result.table1
    for name in ("U", "M", "L"):
        ds = run(name)
        t = ds["period"].values
        top_min = minima(t, ds["top_rao"].values)
        shift = phase_shift_period(ds)
        cwd = float(ds["capture_width"].max() / ds["waterplane_diameter"])
        table1.append((name, ds, shift))
        q[f"{name}_phase_shift_period_s"] = shift
        q[f"{name}_peak_cw_over_dw"] = cwd
        out(f"{name:5s} {_fmt(peaks(t, ds['top_rao'].values)):22s} "
            f"{_fmt(peaks(t, ds['bottom_rao'].values)):22s} {_fmt(shift):16s} "
            f"{_fmt(top_min):16s} {cwd:<10.1%}")
    shifts = [abs(s) if s is not None else None for _, _, s in table1]
    ordered = all(a is not None and b is not None and a > b for a, b in zip(shifts, shifts[1:]))
    q["phase_shift_decreases_U_M_L"] = bool(ordered)
    rows.append(("phase shift period decreases U -> M -> L", "yes",
                 "yes" if ordered else "no", ", ".join(_fmt(s) for _, _, s in table1) + " s"))
    if shifts[0] is not None:
        rows.append(("case U phase shift period [s]", "1.32", f"{shifts[0]:.3f}",
                     f"{shifts[0] - 1.32:+.3f} s ({(shifts[0] - 1.32) / 1.32:+.1%})"))
    u_min = minima(table1[0][1]["period"].values, table1[0][1]["top_rao"].values)
    q["U_top_rao_min_near_1.32_s"] = None
    if u_min:
        near = min(u_min, key=lambda x: abs(x - 1.32))
        q["U_top_rao_min_near_1.32_s"] = near
        rows.append(("case U: float hardly moves (top RAO min) [s]", "1.32", f"{near:.3f}",
                     f"{near - 1.32:+.3f} s"))
    deflated = case("deflated")
    q["deflated_period_s"] = None
    if deflated is not None:
        period = hydro.rigid_device_heave_period(deflated.equilibrium,
                                                 deflated.database.dataset)
        q["deflated_period_s"] = period
        rows.append(("deflated heave natural period [s] (predicted)", "1.17", f"{period:.3f}",
                     f"{period - 1.17:+.3f} s; measured 1.19: {period - 1.19:+.3f} s"))

    out("\n2. Case M with larger air volumes, PTO optimised at every period")
    fig2 = result.fig2
    for tanks in ("1+3", "1+6", "6+3"):
        ds = run("M", tanks=tanks, optimal_pto=True)
        fig2.append(ds)
        frac = float(ds["capture_width"].max() / ds["waterplane_diameter"])
        tpk = float(ds["period"].values[np.argmax(ds["capture_width"].values)])
        rigid = float(ds["rigid_capture_width_optimal"].max() / ds["waterplane_diameter"])
        out(f"M {tanks}: peak capture width {float(ds['capture_width'].max()):.4f} m = "
            f"{frac:.1%} of D_w = {float(ds['waterplane_diameter']):.4f} m at T = {tpk:.3f} s"
            f"; peaks at {_fmt(peaks(ds['period'].values, ds['capture_width'].values))} s; "
            f"rigid body (optimal) peak {rigid:.1%} of D_w")
        q[f"M_{tanks}_optimal_peak_cw_over_dw"] = frac
        q[f"M_{tanks}_optimal_peak_period_s"] = tpk
        if tanks != "1+3":
            rows.append((f"case M {tanks}, optimal PTO: peak CW / D_w", "> 40 %",
                         f"{frac:.1%}", "agrees" if frac > 0.40 else
                         f"{frac - 0.40:+.1%} below 40 %"))
        else:
            q["rigid_optimal_peak_cw_over_dw"] = rigid
            rows.append(("rigid body, optimal PTO: peak CW / D_w", "about 40 %", f"{rigid:.1%}",
                         f"{rigid - 0.40:+.1%}"))
        if tanks == "6+3":
            xi = ds["basis_amplitude"].values
            rel = float(np.max(np.abs(xi[:, 1] - xi[:, 0])))
            q["M_6+3_optimal_max_relative_excursion_over_A"] = rel
            rows.append(("case M 6+3, optimal PTO: max |cylinder - float| / A", "up to 9",
                         f"{rel:.1f}", f"{rel - 9:+.1f} ({(rel - 9) / 9:+.0%})"))

    out("\n3. Cases M1-M3 (1+3 tanks): constant PTO of the case, and optimal PTO")
    fig3 = result.fig3
    for name in ("M1", "M2", "M3"):
        ds = run(name)
        opt = run(name, optimal_pto=True)
        fig3.append((ds, opt))
        p_const = peaks(ds["period"].values, ds["capture_width"].values)
        p_opt = peaks(opt["period"].values, opt["capture_width"].values)
        # relative to the bound, shoulders of the curves show up as separate resonances
        e_const = peaks(ds["period"].values, (ds["capture_width"] / ds["bound_lambda_2pi"]).values)
        e_opt = peaks(opt["period"].values,
                      (opt["capture_width"] / opt["bound_lambda_2pi"]).values)
        out(f"{name}: constant PTO ({ds.attrs['pto_tubes']} tubes) CW peaks at {_fmt(p_const)}"
            f" s (CW/(lambda/2pi) peaks at {_fmt(e_const)} s); optimal PTO CW peaks at "
            f"{_fmt(p_opt)} s (CW/(lambda/2pi) peaks at {_fmt(e_opt)} s); max CW/D_w "
            f"{float(opt['capture_width'].max() / opt['waterplane_diameter']):.1%}")
        q[f"{name}_constant_cw_peaks"] = len(p_const)
        q[f"{name}_constant_cw_over_bound_peaks"] = len(e_const)
        q[f"{name}_optimal_cw_peaks"] = len(p_opt)
        q[f"{name}_optimal_cw_over_bound_peaks"] = len(e_opt)
        q[f"{name}_optimal_peak_cw_over_dw"] = float(opt["capture_width"].max()
                                                     / opt["waterplane_diameter"])
        rows.append((f"{name}: CW peaks (CW/bound peaks), constant PTO", "2",
                     f"{len(p_const)} ({len(e_const)})",
                     "agrees" if len(p_const) == 2 else f"{len(p_const) - 2:+d}"))
        rows.append((f"{name}: CW peaks (CW/bound peaks), optimal PTO", "3 (generally)",
                     f"{len(p_opt)} ({len(e_opt)})",
                     "agrees" if len(p_opt) == 3 else f"{len(p_opt) - 3:+d}"))

    out("\n   constant PTO dampings (open tubes; fewer tubes = more damping): CW peaks [s]")
    sweep = SWEEP_TUBES
    for name in ("M1", "M2", "M3"):
        main_peak, n_two = [], 0
        line = []
        for tubes in sweep:
            ds = run(name, tubes=tubes)
            pk = peaks(ds["period"].values, ds["capture_width"].values, 0.02)
            n_two += len(pk) >= 2
            main_peak.append(float(ds["period"].values[np.argmax(ds["capture_width"].values)]))
            line.append(f"{tubes}: {_fmt(pk)}")
        out(f"   {name}: " + "; ".join(line))
        longer = all(b >= a for a, b in zip(main_peak, main_peak[1:]))
        q[f"{name}_sweep_two_peaks"] = n_two
        q[f"{name}_sweep_main_peak_s"] = main_peak
        q[f"{name}_main_peak_longer_as_damping_falls"] = bool(longer)
        rows.append((f"{name}: dampings {sweep} tubes with 2 CW peaks", "generally",
                     f"{n_two}/{len(sweep)}", ""))
        rows.append((f"{name}: main peak longer as damping falls", "yes",
                     "yes" if longer else "no", ", ".join(f"{t:.2f}" for t in main_peak) + " s"))

    out("\n   best power along the middle section (paper: between M2 and M3, where the bag "
        "exerts no mean vertical force on the float)")
    best = {}
    for name in ("M1", "M2", "M3", "M"):
        force = case(name).equilibrium.vertical_force
        const = float(run(name)["capture_width"].max())
        opt = float(run(name, optimal_pto=True)["capture_width"].max())
        best[name] = (const, opt)
        out(f"   {name}: bag's vertical force on the float {force:+8.2f} N; peak CW "
            f"{const:.3f} m (9 tubes), {opt:.3f} m (optimal PTO)")
    best_const = max(best, key=lambda k: best[k][0])
    best_opt = max(best, key=lambda k: best[k][1])
    q["best_case_constant"] = best_const
    q["best_case_optimal"] = best_opt
    rows.append(("case of highest peak CW, M1..M3 and M (9 tubes / optimal)", "M2-M3",
                 f"{best_const}/{best_opt}", ""))

    tangent = tangent_distance(case("M1"))
    q["M1_tangent_distance_pressure_mm"] = tangent["pressure_mm"]
    q["M1_tangent_distance_volume_L"] = tangent["volume_L"]
    out(f"\n4. Statics: M1 lies {tangent['pressure_mm']:+.3f} mm of water and "
        f"{tangent['volume_L']:.3f} L from the upper vertical tangent (P = "
        f"{tangent['tangent_pressure_m']:.5f} m, V = {tangent['tangent_volume_L']:.3f} L)")
    return result


def print_table(rows, out: Callable = print) -> None:
    """The model-vs-paper table of `Comparison.rows`."""
    out("\nModel vs paper")
    out(f"{'quantity':52s} {'paper':>13s} {'model':>8s}  difference")
    for q, paper, model, diff in rows:
        out(f"{q:52s} {paper:>13s} {model:>8s}  {diff}")
