"""Plots of the statics (paper figure 5 layout), written by `bagwec.plotting.save`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.plotting.save import pyplot, save_figure

__all__ = ["plot_trajectory", "trajectory_figure", "draw_trajectory", "draw_device"]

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


def draw_device(ax, eq, color: str = "k", label: str | None = None, lw: float = 1.5) -> None:
    """Meridian section of an equilibrium: bag profile (line width ``lw``), cone, pipe and
    cylinder outlines."""
    device = eq.device
    r = np.concatenate([-eq.nodes_r[::-1], eq.nodes_r])
    z = np.concatenate([eq.nodes_z[::-1], eq.nodes_z])
    ax.plot(r, z, "-", color=color, label=label, lw=lw)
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


def _same_point(a, b) -> bool:
    return (getattr(a.case, "name", None) == getattr(b.case, "name", None)
            and abs(a.bag_volume - b.bag_volume) <= 1e-9)


def trajectory_figure(traj, scenario_dir: Path | None = None, case=None):
    """The Figure of `plot_trajectory` (not written); see there."""
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 5.5), gridspec_kw=dict(width_ratios=[1.2, 1]))
    draw_trajectory(ax, traj)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    points = [(case, True)] if case is not None else []
    points += [(eq, False) for eq in _cases_for(traj.device, scenario_dir)
               if case is None or not _same_point(eq, case)]
    for k, (eq, own) in enumerate(points):
        c = colors[k % len(colors)]
        name = eq.case.name if eq.case is not None else "case"
        mark = " (this file)" if own and len(points) > 1 else ""
        on_s = eq.pressure_m is not None  # a deflated bag has no pressure: not on the S
        if on_s:
            ax.plot([eq.pressure_m] * 2, [eq.z_top, eq.z_bottom], "*" if own else "s",
                    color=c, ms=11 if own else 6, label=f"{name} ({eq.branch}){mark}")
        note = "" if on_s else ", not on the trajectory (no bag pressure)"
        draw_device(ax2, eq, color=c, label=f"{name}: {eq.bag_volume * 1e3:.2f} L{mark}{note}",
                    lw=2.0 if own else 1.2)
    ax2.axhline(0.0, color="tab:blue", lw=0.8)
    ax2.set_aspect("equal")
    ax2.set_xlabel("r [m]")
    ax2.set_ylabel("z [m]")
    if not points:
        ax2.set_axis_off()
        ax2.set_title("no case to draw", fontsize=10)
    elif len(points) == 1:
        ax2.set_title(f"mean bag shape of case {points[0][0].case.name}")
    elif case is not None:
        ax2.set_title(f"mean bag shapes: case {case.case.name} (this file, thick)\n"
                      "and the paper's cases beside it", fontsize=10)
    else:
        ax2.set_title("mean bag shapes of the paper's cases", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    if points:
        ax2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def plot_trajectory(traj, path: Path, scenario_dir: Path | None = None, case=None) -> Path:
    """Top and bottom elevation vs pressure with the cases marked, and their bag shapes.

    Parameters
    ----------
    traj : Trajectory
    path : Path
        PNG file to write.
    scenario_dir : Path, optional
        Folder of the paper's case files to mark too (``case_U.toml`` .. ``case_M3.toml``,
        those with the same device); a folder without them adds nothing.
    case : Equilibrium, optional
        The scenario's own mean equilibrium (`bagwec.statics.trajectory.solve_case`),
        marked with a star and drawn first, whatever the folder holds.
    """
    return save_figure(trajectory_figure(traj, scenario_dir, case), path)
