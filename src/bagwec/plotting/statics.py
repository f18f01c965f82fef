"""Plots of the statics (paper figure 5 layout), written by `bagwec.plotting.save`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["plot_trajectory", "draw_trajectory", "draw_device"]

_CASE_FILES = ("case_U.toml", "case_M.toml", "case_L.toml", "case_M1.toml", "case_M2.toml",
               "case_M3.toml")


def _cases_for(device, scenario_dir: Path | None):
    """Equilibria of the scenario files next to ``scenario_dir`` that share this device."""
    from bagwec.config.scenario import load_scenario
    from bagwec.statics.trajectory import solve_case

    out = []
    if scenario_dir is None:
        return out
    for name in _CASE_FILES:
        path = scenario_dir / name
        if not path.exists():
            continue
        sc = load_scenario(path)
        if sc.device != device:
            continue
        out.append(solve_case(device, sc.case))
    return out


def draw_trajectory(ax, traj) -> None:
    """Top and bottom elevation of the bag against pressure, vertical tangents circled."""
    p = traj.pressure / traj.device.water.rho_g
    ax.plot(p, traj.z_top, "k-", label="top of bag")
    ax.plot(p, traj.z_bottom, "k--", label="bottom of bag")
    for tp in traj.turning_points:
        ax.plot([tp.pressure_m] * 2, [tp.z_top, tp.z_bottom], "o", mfc="none", mec="tab:red")
    ax.set_xlabel("bag pressure P [m of water]")
    ax.set_ylabel("elevation z [m]")
    ax.set_title("static trajectory (vertical tangents circled)")


def draw_device(ax, eq, color: str = "k", label: str | None = None) -> None:
    """Meridian section of an equilibrium: bag profile, cone, pipe and cylinder outlines."""
    device = eq.device
    r = np.concatenate([-eq.nodes_r[::-1], eq.nodes_r])
    z = np.concatenate([eq.nodes_z[::-1], eq.nodes_z])
    ax.plot(r, z, "-", color=color, label=label)
    fb, cyl = device.float_body, device.cylinder
    apex = -eq.draught
    top = apex + fb.cone_height
    rt = fb.tan_alpha * fb.cone_height
    ax.plot([-rt, 0, rt], [top, apex, top], ":", color=color, lw=0.8)
    for side in (-1, 1):  # the pipe from the cone's apex down to the top of the bag
        ax.plot([side * fb.pipe_radius] * 2, [apex, eq.z_top], ":", color=color, lw=0.8)
    zc = eq.z_bottom
    ax.plot([-cyl.radius, -cyl.radius, cyl.radius, cyl.radius, -cyl.radius],
            [zc, zc - cyl.height, zc - cyl.height, zc, zc], ":", color=color, lw=0.8)


def plot_trajectory(traj, path: Path, scenario_dir: Path | None = None) -> Path:
    """Top and bottom elevation vs pressure with the cases marked, and their bag shapes.

    Parameters
    ----------
    traj : Trajectory
    path : Path
        PNG file to write.
    scenario_dir : Path, optional
        Folder of the case files to mark (those with the same device).
    """
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 5.5), gridspec_kw=dict(width_ratios=[1.2, 1]))
    draw_trajectory(ax, traj)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, eq in enumerate(_cases_for(traj.device, scenario_dir)):
        c = colors[k % len(colors)]
        ax.plot([eq.pressure_m] * 2, [eq.z_top, eq.z_bottom], "s", color=c,
                label=f"{eq.case.name} ({eq.branch})")
        draw_device(ax2, eq, color=c, label=f"{eq.case.name}: {eq.bag_volume * 1e3:.2f} L")
    ax2.axhline(0.0, color="tab:blue", lw=0.8)
    ax2.set_aspect("equal")
    ax2.set_xlabel("r [m]")
    ax2.set_ylabel("z [m]")
    ax2.set_title("bag shapes at the marked points")
    ax.legend(fontsize=8, loc="best")
    ax2.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return save_figure(fig, path)
