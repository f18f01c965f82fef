"""PNG plots of a ``bagwec run`` folder (`bagwec.workflow.run`), by `bagwec.plotting.save`.

``shape.png``: the static S trajectory with the case marked, and the mean bag shape with the
extreme shapes reached in the run; ``raos.png``: the linear RAOs (top and bottom heave, p1,
p2, power, capture width with its lambda/2pi and Budal bounds) with the nonlinear and FMU
estimates of the runs on top; ``fit.png``: radiation fit quality
(`bagwec.plotting.radiation.plot_fit`); ``timeseries.png``: wave, heaves, pressures, power
of the nonlinear model and, if the run has one, the FMU; ``spectra.png``: response power
spectra of top and bottom heave (and p1) against the linear prediction |H|^2 S.

Each ``plot_*`` writes the Figure its ``*_figure`` builds (the builders are what the
tests inspect).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bagwec.plotting.radiation import plot_fit
from bagwec.plotting.rao import draw_capture_width
from bagwec.plotting.save import pyplot, save_figure
from bagwec.plotting.statics import draw_device, draw_trajectory

__all__ = ["write_plots", "plot_shape", "plot_raos", "plot_timeseries", "plot_spectra",
           "shape_figure", "raos_figure", "timeseries_figure", "spectra_figure"]

_COLORS = {"linear": "k", "nonlinear": "tab:blue", "fmu": "tab:orange"}
_RUN_LABELS = {"linear": "linear", "nonlinear": "nonlinear", "fmu": "FMU"}


def shape_figure(outcome):
    """Trajectory (P vs z of the bag's top and bottom) with the case, and the bag shapes."""
    plt = pyplot()
    traj, eq = outcome.trajectory, outcome.equilibrium
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 5), gridspec_kw=dict(width_ratios=[1.2, 1]))
    draw_trajectory(ax, traj)
    ax.plot([eq.pressure_m] * 2, [eq.z_top, eq.z_bottom], "s", color="tab:blue",
            label=f"case {eq.case.name} ({eq.branch}), {eq.bag_volume * 1e3:.2f} L")
    ax.legend(fontsize=8)
    draw_device(ax2, eq, color="tab:blue", label="mean shape")
    for s in outcome.seas[:1]:
        ds = s.nonlinear
        if ds is None or ds.sizes["time"] < 2:
            continue
        zt = ds["z_top"].values
        for j, label in ((int(np.argmax(zt)), "top highest"), (int(np.argmin(zt)), "top lowest")):
            dz_top, dz_bot = ds["z_top"].values[j], ds["z_bottom"].values[j]
            ax2.plot([0, 0], [eq.z_top + dz_top, eq.z_bottom + dz_bot], "_", ms=14,
                     label=f"{label}: {dz_top * 1e3:+.1f} / {dz_bot * 1e3:+.1f} mm")
    ax2.axhline(0.0, color="tab:blue", lw=0.8)
    ax2.set_aspect("equal")
    ax2.set_xlabel("r [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title("mean bag shape; extreme top/bottom of the run")
    ax2.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def plot_shape(outcome, path: Path) -> Path:
    """Write `shape_figure` to ``path``."""
    return save_figure(shape_figure(outcome), path)


def _binned(omega, values, weights, n_bins=24):
    """Weighted means of complex values in frequency bins (for the RAO plot)."""
    edges = np.linspace(omega.min(), omega.max(), n_bins + 1)
    idx = np.clip(np.digitize(omega, edges) - 1, 0, n_bins - 1)
    out_w, out_v = [], []
    for b in range(n_bins):
        m = idx == b
        if not np.any(m) or np.sum(weights[m]) == 0:
            continue
        out_w.append(np.sum(omega[m] * weights[m]) / np.sum(weights[m]))
        out_v.append(np.sum(values[m] * weights[m]) / np.sum(weights[m]))
    return np.array(out_w), np.array(out_v)


def raos_figure(outcome):
    """Linear RAOs against period, with the runs' transfer-function estimates as markers."""
    from bagwec.validation.analysis import RESPONSE_NAMES

    plt = pyplot()
    resp = outcome.response
    rho_g = outcome.scenario.device.water.rho_g
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    period = resp["period"].values
    keep = (period >= 0.6) & (period <= 4.0)
    panels = [("z_top", "top_rao", "top heave |RAO| [m/m]", 1.0),
              ("z_bottom", "bottom_rao", "bottom heave |RAO| [m/m]", 1.0),
              ("p1", "p1_rao", "|p1| [m of water / m]", rho_g),
              ("p2", "p2_rao", "|p2| [m of water / m]", rho_g)]
    flat = axes.ravel()
    regular_labelled = set()  # one legend entry per run for all the regular seas
    for ax, (name, var, label, scale) in zip(flat, panels):
        ax.plot(period[keep], resp[var].values[keep], "k-", lw=1.2, label="linear")
        for s in outcome.seas:
            a = s.analysis
            if s.sea.kind == "jonswap" and "spectra" in a:
                e = s.components.amplitude * np.exp(1j * s.components.phase)
                w = s.components.omega
                weights = np.abs(e)**2
                weights = np.where(weights >= 0.02 * weights.max(), weights, 0.0)
                for run in ("nonlinear", "fmu"):
                    if run in a["spectra"]:
                        h = a["spectra"][run][name] / np.where(e == 0, 1, e)
                        wb, hb = _binned(w, h, weights)
                        mark = "o" if run == "nonlinear" else "x"
                        ax.plot(2 * math.pi / wb, np.abs(hb) / scale, mark, ms=4,
                                color=_COLORS[run], mfc="none",
                                label=(f"{_RUN_LABELS[run]} ({s.sea.label})"
                                       if name == "z_top" else None))
            elif s.sea.kind == "regular" and "harmonics" in a:
                for run in ("nonlinear", "fmu"):
                    if run in a["harmonics"]:
                        mark = "o" if run == "nonlinear" else "x"
                        ax.plot(s.sea.period, abs(a["harmonics"][run][name][0]) / scale, mark,
                                color=_COLORS[run], mfc="none", ms=6,
                                label=(f"{_RUN_LABELS[run]} (regular seas, 1st harmonic)"
                                       if name == "z_top" and run not in regular_labelled
                                       else None))
                        if name == "z_top":
                            regular_labelled.add(run)
        ax.set_xlabel("period [s]")
        ax.set_ylabel(label)
        ax.set_title(RESPONSE_NAMES[name][0], fontsize=9)
    ax = flat[4]
    ax.plot(period[keep], resp["power"].values[keep], "k-", lw=1.2)
    for s in outcome.seas:
        if s.sea.kind == "regular" and s.analysis.get("mean_power"):
            for run in ("nonlinear", "fmu"):
                value = s.analysis["mean_power"].get(run)
                if value is not None:
                    ax.plot(s.sea.period, value / s.sea.amplitude**2,
                            "o" if run == "nonlinear" else "x", color=_COLORS[run], mfc="none")
    ax.set_xlabel("period [s]")
    ax.set_ylabel("mean power / A^2 [W/m2]")
    ax.set_title("absorbed power (linear; markers: runs)", fontsize=9)
    ax = flat[5]
    draw_capture_width(ax, period[keep], resp["capture_width"].values[keep],
                       resp["bound_lambda_2pi"].values[keep], resp["bound_budal"].values[keep])
    ax.set_title("capture width (linear) and its bounds", fontsize=9)
    ax.legend(fontsize=7)
    flat[0].legend(fontsize=6, loc="lower right")
    fig.suptitle(f"case {outcome.scenario.name}: linear RAOs (lines) and runs (markers)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def plot_raos(outcome, path: Path) -> Path:
    """Write `raos_figure` to ``path``."""
    return save_figure(raos_figure(outcome), path)


#: Line styles of the time series: (quantity, run) -> plot keywords. The quantities of one
#: panel differ in hue (blue, green); the nonlinear run is a wide light line, the FMU a
#: thin dark dashed (top, p1) or dotted (bottom, p2) line drawn on it.
_TS_STYLE = {
    (0, "nonlinear"): dict(color="#6baed6", lw=2.2, ls="-"),
    (1, "nonlinear"): dict(color="#74c476", lw=2.2, ls="-"),
    (0, "fmu"): dict(color="#08306b", lw=0.9, ls="--"),
    (1, "fmu"): dict(color="#00441b", lw=1.0, ls=":"),
}
_TS_NAMES = {"eta": "wave", "z_top": "top (float)", "z_bottom": "bottom (cylinder)",
             "p1": "p1", "p2": "p2", "pto_power": "PTO power"}


def _drawn(ds) -> bool:
    return ds is not None and ds.sizes.get("time", 0) >= 2


def timeseries_figure(outcome, last: float = 30.0):
    """The last ``last`` seconds of the first sea state: wave, heaves, pressures, power.

    The nonlinear model always; the FMU on top if the run has its time series. The title
    says which are drawn (and why the FMU is not, from the sea's ``fmu_status``).
    """
    plt = pyplot()
    s = outcome.seas[0]
    rho_g = outcome.scenario.device.water.rho_g
    fig, axes = plt.subplots(4, 1, figsize=(10, 8), sharex=True)
    panels = [(("eta",), "wave elevation [mm]", 1e3),
              (("z_top", "z_bottom"), "heave [mm]", 1e3),
              (("p1", "p2"), "dynamic pressure [mm of water]", 1e3 / rho_g),
              (("pto_power",), "PTO power [W]", 1.0)]
    runs = [(run, ds) for run, ds in (("nonlinear", s.nonlinear), ("fmu", s.fmu)) if _drawn(ds)]
    for run, ds in runs:
        t = ds["time"].values
        m = t >= t[-1] - last
        for ax, (names, label, scale) in zip(axes, panels):
            for k, name in enumerate(names):
                ax.plot(t[m], ds[name].values[m] * scale, **_TS_STYLE[(k, run)],
                        label=f"{_TS_NAMES[name]}, {_RUN_LABELS[run]}")
            ax.set_ylabel(label, fontsize=8)
    for ax in axes:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[-1].set_xlabel("time [s]")
    if any(run == "fmu" for run, _ in runs):
        what = "nonlinear model (wide solid) and FMU (thin dashed/dotted, on top)"
    else:
        status = getattr(s, "fmu_status", "not run") or "not run"
        what = f"nonlinear model (FMU {status})"
    fig.suptitle(f"case {outcome.scenario.name}, {s.sea.label}: {what}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_timeseries(outcome, path: Path, last: float = 30.0) -> Path:
    """Write `timeseries_figure` to ``path``."""
    return save_figure(timeseries_figure(outcome, last=last), path)


def _smooth(values, n=7):
    kernel = np.ones(n) / n
    return np.convolve(values, kernel, mode="same")


def _spectra_sea(outcome):
    return next((s for s in outcome.seas if s.sea.kind == "jonswap" and "spectra" in s.analysis),
                None)


def spectra_figure(outcome):
    """Response spectra |Y_k|^2 / (2 dw) of the first irregular sea vs |H|^2 S (smoothed);
    None if the run has no irregular sea with spectra."""
    s = _spectra_sea(outcome)
    if s is None:
        return None
    plt = pyplot()
    a = s.analysis
    w, dw = a["omega"], a["d_omega"]
    rho_g = outcome.scenario.device.water.rho_g
    fig, axes = plt.subplots(1, 4, figsize=(14, 4))
    axes[0].plot(w, _smooth(a["wave_spectrum"]) * 1e6, "k-")
    axes[0].set_title("wave spectrum S(w)", fontsize=9)
    axes[0].set_ylabel("S(w) [mm2 s/rad]")
    for ax, name, scale, unit in ((axes[1], "z_top", 1e3, "mm2 s/rad"),
                                  (axes[2], "z_bottom", 1e3, "mm2 s/rad"),
                                  (axes[3], "p1", 1e3 / rho_g, "(mm of water)2 s/rad")):
        for run in ("linear", "nonlinear", "fmu"):
            if run not in a["spectra"]:
                continue
            spec = np.abs(a["spectra"][run][name] * scale)**2 / (2 * dw)
            style = {"linear": "-", "nonlinear": "-", "fmu": "--"}[run]
            ax.plot(w, _smooth(spec), style, color=_COLORS[run], lw=1.2,
                    label=_RUN_LABELS[run] + (", |H|^2 S" if run == "linear" else ""))
        ax.set_title(f"{name} response spectrum", fontsize=9)
        ax.set_ylabel(f"spectral density [{unit}]")
        ax.legend(fontsize=7)
    for ax in axes:
        ax.set_xlabel("omega [rad/s]")
        ax.set_xlim(w.min(), min(w.max(), 12.0))
    fig.suptitle(f"case {outcome.scenario.name}, {s.sea.label}: spectra over the "
                 f"{2 * math.pi / dw:g} s window (7-bin moving average)", fontsize=10)
    fig.tight_layout()
    return fig


def plot_spectra(outcome, path: Path) -> Path | None:
    """Write `spectra_figure` to ``path``; None (nothing written) without an irregular sea."""
    fig = spectra_figure(outcome)
    return None if fig is None else save_figure(fig, path)


def write_plots(outcome) -> dict:
    """All plots of a run into its folder; {name: path} of those written."""
    out = Path(outcome.out)
    files = {"shape": plot_shape(outcome, out / "shape.png")}
    if outcome.response is not None:
        files["raos"] = plot_raos(outcome, out / "raos.png")
    if outcome.fit is not None:
        files["fit"] = plot_fit(outcome.fit, out / "fit.png")
    if outcome.seas and outcome.seas[0].nonlinear.sizes["time"] > 1:
        files["timeseries_plot"] = plot_timeseries(outcome, out / "timeseries.png")
    spectra = plot_spectra(outcome, out / "spectra.png")
    if spectra is not None:
        files["spectra"] = spectra
    return files
