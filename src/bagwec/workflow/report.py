"""``report.md`` of a ``bagwec run`` folder: stages, model, validation tables, plots."""

from __future__ import annotations

from pathlib import Path

__all__ = ["write_report", "validation_markdown", "format_value"]


def format_value(value, kind: str = "") -> str:
    """A number for a table (4 significant digits), '-' for None."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if kind == "phase":
        return f"{value:+.4f}"
    if value == 0:
        return "0"
    if abs(value) >= 1e4 or abs(value) < 1e-3:
        return f"{value:.4e}"
    return f"{value:.4g}"


def _flag(passed) -> str:
    return {True: "pass", False: "**FAIL**", None: "-"}[passed]


def _err(row, which) -> str:
    value = getattr(row, f"error_{which}")
    tol = getattr(row, f"tol_{which}")
    if value is None:
        return "-"
    if row.kind in ("phase", "rest"):
        return f"{value:.2e} (tol {tol:g})"
    return f"{100 * value:.2f} % (tol {100 * tol:g} %)"


def validation_markdown(rows) -> str:
    """Markdown table of `bagwec.validation.analysis.Comparison` rows."""
    lines = ["| quantity | unit | linear | nonlinear | FMU | nonlinear vs linear | | "
             "FMU vs nonlinear | |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        quantity = r.quantity.replace("|", "\\|")  # a literal | inside a table cell
        lines.append(f"| {quantity} | {r.unit} | {format_value(r.linear, r.kind)} | "
                     f"{format_value(r.nonlinear, r.kind)} | {format_value(r.fmu, r.kind)} | "
                     f"{_err(r, 'nonlinear')} | {_flag(r.passed_nonlinear)} | "
                     f"{_err(r, 'fmu')} | {_flag(r.passed_fmu)} |")
    return "\n".join(lines)


def _stage_lines(outcome) -> list[str]:
    lines = ["| stage | wall time [s] |", "| --- | --- |"]
    for name, seconds in outcome.stage_times.items():
        lines.append(f"| {name} | {seconds:.2f} |")
    lines.append(f"| total | {sum(outcome.stage_times.values()):.2f} |")
    return lines


def _model_lines(outcome) -> list[str]:
    eq, sc = outcome.equilibrium, outcome.scenario
    case = sc.case
    lines = [f"- case **{case.name}**: bag volume {eq.bag_volume * 1e3:.3f} L, tanks "
             f"{case.tanks_v1}+{case.tanks_v2}, {case.pto_tubes} open PTO tubes",
             f"- statics: mean pressure {eq.pressure_m or 0.0:.5f} m of water"
             + (f" (table {case.pressure_table / sc.device.water.rho_g:.4f} m)"
                if case.pressure_table is not None else "")
             + f", branch {eq.branch}, z top {eq.z_top:.4f} m, z bottom {eq.z_bottom:.4f} m, "
             f"float draught {eq.draught:.4f} m",
             f"- hydrodynamics: {outcome.database_source}"]
    if outcome.fit is not None:
        r = outcome.fit.report
        lines.append(f"- radiation fit ({r.method}): {r.n_states} states (order {r.order}, "
                     f"subspace rank "
                     f"{r.subspace_rank}), max relative error {r.max_rel_error:.3g} over "
                     f"{r.band[0]:.3g}-{r.band[1]:.3g} rad/s, stable {r.stable}, passivity "
                     f"margin {r.passivity_margin:.2g}"
                     + ("" if r.response_error is None else
                        f", fitted on the responses: largest first-order output change "
                        f"{r.response_error:.2%} of its peak"))
    m = outcome.model
    if m is not None:
        lines.append(f"- nonlinear model: {m.n_x} states ({m.n_r} radiation), PTO law "
                     f"{m.pto_law}; CVODES with the right-hand side compiled to C")
    if outcome.response is not None and outcome.linear.model.has_air:
        resp = outcome.response
        i = int(resp["power"].values.argmax())
        lines.append(f"- linear model: power RAO peak {float(resp['power'][i]):.4g} W/m2 at "
                     f"T = {float(resp['period'][i]):.3f} s")
    if outcome.fmu_export is not None:
        f = outcome.fmu_export
        lines.append(f"- FMU: `{Path(f.path).name}` (FMI 2.0 ME + CS), {f.fmu_bytes / 1e6:.2f} MB,"
                     f" {f.n_states} states, compiled in {f.compile_time_s:.1f} s")
    return lines


def _sea_section(outcome, i, s) -> list[str]:
    st = outcome.settings
    lines = [f"### Sea state {i + 1}: {s.sea.label}", ""]
    lines.append(f"- nonlinear run: status **{s.status}**"
                 + (f" ({s.limit} at t = {s.limit_time:.3f} s)" if s.status != "ok" else "")
                 + f", {st.duration:g} s simulated in {s.wall_time_s:.1f} s")
    lines.append(f"- FMU run: {s.fmu_status}"
                 + (f" in {s.fmu_wall_time_s:.1f} s" if s.fmu_status == "ok" else ""))
    if s.nonlinear is not None and s.nonlinear.sizes["time"]:
        ex = s.excursion()
        lines.append(f"- max |z top| {ex['max_abs_z_top_m'] * 1e3:.2f} mm, max |z bottom| "
                     f"{ex['max_abs_z_bottom_m'] * 1e3:.2f} mm, bag volume "
                     f"{ex['bag_volume_min_m3'] * 1e3:.3f}-{ex['bag_volume_max_m3'] * 1e3:.3f} L")
    a = s.analysis
    if a.get("energy") is not None:
        e = a["energy"]
        share = e["fabric_damping_share"]
        lines.append(f"- energy over the last {e['window_s']:g} s: PTO absorbed "
                     f"{format_value(e['pto_energy_J'])} J, fabric damping of the fast bag "
                     f"modes dissipated {format_value(e['fabric_damping_energy_J'])} J, "
                     + ("(no PTO energy: no share)" if share is None else
                        f"E_fabric / E_PTO = {share:.3g}"))
    if not a.get("rows"):
        lines += ["", "No validation table (no linear model, or the run stopped early).", ""]
        return lines
    if not a.get("graded", True):
        lines.append(f"- amplitude {s.sea.amplitude_scale:g} m is above "
                     f"linear_check_max_amplitude_m = {st.linear_check_max_amplitude:g} m: "
                     "nonlinear vs linear is shown, not graded")
    if s.sea.kind == "jonswap":
        lo, hi = a["peak_band"]
        mp = a["mean_power"]
        lines.append(f"- irregular-sea validation over the last {st.window:g} s (one repeat "
                     f"period of the sea, {len(a['omega'])} components, d omega "
                     f"{a['d_omega']:.4g} rad/s); amplitudes and phases at the peak are "
                     f"least-squares transfer functions over {lo:.3f}-{hi:.3f} rad/s "
                     f"(S >= S_max / 2)")
        lines.append(f"- mean power: spectral prediction sum_k a_k^2 P(w_k) = "
                     f"{mp['linear']:.5g} W, nonlinear {mp['nonlinear']:.5g} W"
                     + (f", FMU {mp['fmu']:.5g} W" if mp.get('fmu') is not None else ""))
    elif s.sea.kind == "regular":
        lines.append(f"- first harmonic over the last whole periods of the {st.window:g} s "
                     "window, per unit wave amplitude")
    lines += ["", validation_markdown(a["rows"]), ""]
    return lines


def write_report(outcome, path) -> Path:
    """Write the markdown report of a run; returns its path."""
    st = outcome.settings
    sc = outcome.scenario
    verdict = {"pass": "PASS", "fail": "FAIL", "not graded": "NOT GRADED (no check was graded: "
               "see the notes and the sea states)"}[outcome.verdict]
    lines = [f"# bagwec run: case {sc.name} ({Path(sc.path).name})", "",
             f"**Validation: {verdict}**", "",
             f"Command: `{outcome.command}`", "",
             "## Stages", "", *_stage_lines(outcome), "", "## Model", "",
             *_model_lines(outcome), ""]
    if outcome.notes:
        lines += ["Notes:", ""] + [f"- {n}" for n in outcome.notes] + [""]
    lines += ["## Validation", "",
              "Nonlinear (CasADi CVODES) against the linear frequency-domain model, FMU (FMPy "
              "Co-Simulation) against the nonlinear model. Tolerances: amplitudes "
              f"{100 * st.tol_amplitude:g} %, phases {st.tol_phase:g} rad, mean power "
              f"{100 * st.tol_power:g} %, response variances {100 * st.tol_spectrum:g} %, "
              f"FMU {100 * st.tol_fmu:g} % ({st.tol_fmu:g} rad on phases). Phases are relative "
              f"to the incident wave at the device axis, x(t) = Re(X e^(+i w t)). Run: "
              f"transient {st.transient:g} s discarded, window {st.window:g} s, dt "
              f"{st.dt:g} s, rtol {st.rtol:g}, FMU step {st.fmu_step:g} s.", ""]
    for i, s in enumerate(outcome.seas):
        lines += _sea_section(outcome, i, s)
    lines += ["## Files", ""]
    for name, file in outcome.files.items():
        if name == "report":
            continue
        lines.append(f"- {name}: `{Path(file).name}`")
    figs = [(k, v) for k, v in outcome.files.items() if str(v).endswith(".png")]
    if figs:
        lines += ["", "## Plots", ""]
        for name, file in figs:
            lines += [f"![{name}]({Path(file).name})", ""]
    path = Path(path)
    path.write_text("\n".join(lines).rstrip() + "\n")
    return path

