"""Regenerate tests/data/float_alone.nc: capytaine BEM database of the float alone in heave.

Geometry (the design's trial calibration): a cone of half-angle 37.5 deg about the vertical axis,
apex at z = -0.65 m (waterline radius tan(37.5 deg) * 0.65 = 0.4988 m), a pipe of radius
0.02 m and length 0.32 m below the apex (closed by a disc at z = -0.97 m), water depth 3 m,
fresh water.  Axisymmetric mesh (RotationSymmetricMesh, 48 sectors) with a symmetric lid at
z = 0 to remove irregular frequencies, fortran finite-depth Prony decomposition, frequencies
0.3..25 rad/s.  A_inf is the deep-water infinite-frequency added mass (the finite-depth
omega = inf solve needs capytaine's randomised python Prony: 3.3 % scatter of A_inf).

The file is written in the PAPER's time convention e^{+i w t}: the excitation force is the
complex conjugate of capytaine's (A and B are real and convention-free).  Attribute
``convention = "exp(+iwt)"``; ``displaced_mass`` [kg] and ``waterplane_area`` [m^2] attributes.

Run:  .venv/bin/python tests/data/make_float_alone.py
"""

from pathlib import Path

import numpy as np
import xarray as xr

RHO = 1000.0
G = 9.81
DEPTH = 3.0
HALF_ANGLE = np.radians(37.5)
APEX_Z = -0.65
PIPE_RADIUS = 0.02
PIPE_LENGTH = 0.32
N_SECTORS = 48


def profile_points(n_cone: int = 40, n_pipe: int = 12, n_bottom: int = 3) -> np.ndarray:
    """Meridian (r, z) points from the axis at the pipe bottom, outward then upward [m]."""
    r_w = np.tan(HALF_ANGLE) * (-APEX_Z)
    z_bottom = APEX_Z - PIPE_LENGTH
    z_joint = APEX_Z + PIPE_RADIUS / np.tan(HALF_ANGLE)
    bottom = np.column_stack([np.linspace(0.0, PIPE_RADIUS, n_bottom + 1), np.full(n_bottom + 1,
                                                                                   z_bottom)])
    pipe = np.column_stack([np.full(n_pipe + 1, PIPE_RADIUS), np.linspace(z_bottom, z_joint,
                                                                          n_pipe + 1)])
    s = np.linspace(0.0, 1.0, n_cone + 1)
    cone = np.column_stack([PIPE_RADIUS + s * (r_w - PIPE_RADIUS), z_joint * (1.0 - s)])
    return np.vstack([bottom, pipe[1:], cone[1:]])


def wedge_mesh(points_rz: np.ndarray, n: int):
    """One 2 pi / n sector of the surface of revolution of a meridian polyline."""
    import capytaine as cpt

    c, s = np.cos(2 * np.pi / n), np.sin(2 * np.pi / n)
    p0 = np.column_stack([points_rz[:, 0], np.zeros(len(points_rz)), points_rz[:, 1]])
    p1 = np.column_stack([c * points_rz[:, 0], s * points_rz[:, 0], points_rz[:, 1]])
    m = len(points_rz)
    faces = np.array([(i, i + m, i + m + 1, i + 1) for i in range(m - 1)])
    return cpt.Mesh(vertices=np.vstack([p0, p1]), faces=faces)


def main() -> None:
    import capytaine as cpt

    pts = profile_points()
    mesh = cpt.RotationSymmetricMesh(wedge=wedge_mesh(pts, N_SECTORS), n=N_SECTORS)
    r_w = pts[-1, 0]
    lid_pts = np.column_stack([np.linspace(0.0, r_w, 16), np.zeros(16)])
    lid = cpt.RotationSymmetricMesh(wedge=wedge_mesh(lid_pts, N_SECTORS), n=N_SECTORS)
    volume = float(mesh.volume)
    normals_z = mesh.faces_normals[:, 2]
    assert np.all(normals_z[mesh.faces_centers[:, 2] < PIPE_LENGTH + APEX_Z + 1e-9] <= 1e-12)
    print(f"faces {mesh.nb_faces}, volume {volume:.6f} m^3, waterline radius {r_w:.5f} m")
    body = cpt.FloatingBody(mesh=mesh, dofs=cpt.rigid_body_dofs(only=["Heave"]), lid_mesh=lid)
    omega = np.concatenate([np.arange(0.3, 12.0 + 1e-9, 0.15), np.arange(12.5, 25.0 + 1e-9, 0.5)])
    solver = cpt.BEMSolver(green_function=cpt.Delhommeau(
        finite_depth_prony_decomposition_method="fortran"))
    test_matrix = xr.Dataset(coords={"omega": omega, "wave_direction": [0.0],
                                     "radiating_dof": ["Heave"], "water_depth": [DEPTH],
                                     "rho": [RHO], "g": [G]})
    ds = solver.fill_dataset(test_matrix, body, hydrostatics=False)
    deep = cpt.BEMSolver()
    res_inf = deep.solve(cpt.RadiationProblem(body=body, omega=np.inf, radiating_dof="Heave",
                                              water_depth=np.inf, rho=RHO, g=G))
    a_inf = res_inf.added_mass["Heave"]
    for dim in ("water_depth", "rho", "g"):
        if dim in ds.dims:
            ds = ds.squeeze(dim, drop=True)
    out = xr.Dataset(
        {
            "added_mass": ds["added_mass"].transpose("omega", "influenced_dof", "radiating_dof"),
            "radiation_damping": ds["radiation_damping"].transpose("omega", "influenced_dof",
                                                                   "radiating_dof"),
            # paper convention e^{+iwt}: conjugate of capytaine's e^{-iwt} amplitude
            "excitation_force": np.conj(ds["excitation_force"]).transpose(
                "omega", "wave_direction", "influenced_dof"),
            "added_mass_inf": (("influenced_dof", "radiating_dof"), [[a_inf]]),
        }
    )
    out = out.assign_coords(influenced_dof=["float_heave"], radiating_dof=["float_heave"])
    out.attrs.update(convention="exp(+iwt)", water_depth=DEPTH, rho=RHO, g=G,
                     displaced_mass=RHO * volume, waterplane_area=np.pi * r_w**2,
                     waterline_radius=r_w, n_faces=mesh.nb_faces,
                     source="tests/data/make_float_alone.py (capytaine 3.0.0)")
    path = Path(__file__).with_name("float_alone.nc")
    ex = out["excitation_force"]
    store = out.drop_vars("excitation_force").assign(
        excitation_force_re=ex.real, excitation_force_im=ex.imag)
    store.to_netcdf(path)
    print(f"wrote {path}; A_inf = {a_inf:.3f} kg; B min {float(out.radiation_damping.min()):.3g}")


if __name__ == "__main__":
    main()
