"""BEM database checks: symmetry, passivity, energy relation, A_inf, convergence, reference.

Fast tests read the committed databases src/bagwec/hydro/data/hydro_<case>.nc (regenerate with
``scripts/make_reference_databases.py``); tests that run the BEM are marked slow, except the
small infinite-frequency hemisphere (integration).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from bagwec.hydro import bem as hydro
from bagwec.hydro import mesh as bm
from tests.conftest import (
    REFERENCE_CASES,
    reference_database,
    reference_path,
    scenario_path,
    solve_equilibrium,
)


def _matrices(ds, name):
    names = list(ds["radiating_dof"].values)
    # (n_omega, n_dof, n_dof), rows = influenced dof
    return ds[name].sel(radiating_dof=names, influenced_dof=names).transpose(
        "omega", "influenced_dof", "radiating_dof").values


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_database_layout(case):
    ds = reference_database(case)
    eq = solve_equilibrium(case)
    n = eq.device.bag.n_elements
    assert ds.sizes["radiating_dof"] == ds.sizes["influenced_dof"] == 2 * n
    for name in ("added_mass", "radiation_damping", "excitation_force", "Froude_Krylov_force",
                 "diffraction_force", "added_mass_inf"):
        assert "long_name" in ds[name].attrs and "units" in ds[name].attrs, name
        assert np.all(np.isfinite(ds[name].values)), name
    assert ds.attrs["time_convention"] == hydro.PAPER_CONVENTION
    assert ds.attrs["mode_definition_version"] == "bagwec-modes-1"
    # the database belongs to this equilibrium: same nodes (statics is deterministic)
    assert np.allclose(ds["bag_node_r"].values, eq.nodes_r, atol=1e-9)
    assert np.allclose(ds["bag_node_z"].values, eq.nodes_z, atol=1e-9)
    x = ds["excitation_force_bem"]  # the BEM's own; ``excitation_force`` is Haskind's
    assert np.allclose(x, ds["Froude_Krylov_force"] + ds["diffraction_force"],
                       atol=1e-9 * float(np.abs(x).max()))
    assert ds.attrs["excitation_method"] == hydro.EXCITATION_METHOD


def entry_asymmetry(m, floor=0.0):
    """|M_ij - M_ji| / max(sqrt(|M_ii M_jj|), floor max_k |M_kk|) per entry, (..., n, n).

    Each entry is judged by its own size: for a symmetric positive semi-definite matrix
    |M_ij| <= sqrt(M_ii M_jj), so the geometric mean of the two diagonals is the natural
    scale of the pair; ``floor`` (a fraction of the largest diagonal) keeps entries whose
    two modes are both negligible from dividing noise by noise.
    """
    d = np.abs(np.diagonal(m, axis1=-2, axis2=-1))
    geo = np.sqrt(d[..., :, None] * d[..., None, :])
    scale = np.maximum(geo, floor * d.max(axis=-1)[..., None, None])
    asym = np.abs(m - np.swapaxes(m, -1, -2))
    return np.divide(asym, scale, out=np.zeros_like(asym), where=scale > 0)


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_added_mass_and_damping_symmetric(case):
    """A(w), A_inf and B(w) symmetric, each entry to its own size (`entry_asymmetry`).

    Measured on the committed databases (2026-12-15; the BEM's constant panels make the
    pair (i, j) and (j, i) differ): A(w) and A_inf at most 1.8e-2 (M) to 3.8e-2 (L,
    cylinder-bag_z_16 at 2.7 rad/s) of sqrt(A_ii A_jj), every entry included (no floor:
    every added mass is resolved); bound 0.1. B(w) with the floor 1e-2 of the largest
    diagonal (float heave): at most 0.105 (U, float-cylinder at 0.3 rad/s); bound 0.3.
    Below that floor the damping of the cylinder and of the deep bag modes (1e-7 to 1e-5
    of the float's) is BEM noise: the pair differs by up to 3.7 times its geometric mean,
    so it is not checked (and it radiates < 1e-5 of the power). The former check against
    the largest entry of the matrix (asymmetry < 1 % of max |M|) let a 100 % error on any
    bag or cylinder entry through.
    """
    ds = reference_database(case)
    a = _matrices(ds, "added_mass")
    assert entry_asymmetry(a).max() < 0.1
    a_inf = ds["added_mass_inf"].transpose("influenced_dof", "radiating_dof").values
    assert entry_asymmetry(a_inf).max() < 0.1
    b = _matrices(ds, "radiation_damping")
    assert entry_asymmetry(b, floor=1e-2).max() < 0.3


def test_entry_asymmetry_sees_a_small_entry():
    """A 20 % error on one bag coupling (< 2e-3 of the largest entry) fails the check; the
    former check (1 % of max |A|) passed it."""
    a = _matrices(reference_database("M"), "added_mass")
    names = list(reference_database("M")["radiating_dof"].values)
    i, j = names.index("bag_r_10"), names.index("bag_z_10")
    bad = a.copy()
    bad[:, i, j] *= 1.2
    assert entry_asymmetry(a).max() < 0.1 <= entry_asymmetry(bad).max()
    old = np.abs(bad - bad.transpose(0, 2, 1)).max(axis=(1, 2)) / np.abs(bad).max(axis=(1, 2))
    assert np.all(old < 0.01)  # invisible to the former check


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_damping_positive_semidefinite(case):
    """Radiated power w^2 x^H B x / 2 >= 0 for any motion: eig(B) >= 0 to round-off."""
    b = _matrices(reference_database(case), "radiation_damping")
    eig = np.linalg.eigvalsh(0.5 * (b + b.transpose(0, 2, 1)))  # (n_omega, n_dof)
    assert np.all(eig.min(axis=1) >= -1e-4 * eig.max(axis=1))


def _haskind_factor(ds, case):
    eq = solve_equilibrium(case)
    rho, g, h = eq.device.water.rho, eq.device.water.g, eq.device.water.depth
    w, k = ds.omega.values, ds.wavenumber.values
    v_g = w / (2 * k) * (1 + 2 * k * h / np.sinh(2 * k * h))
    return k / (4 * rho * g * v_g)  # c = k / (4 rho g v_g), B = c |X|^2


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_energy_relation_float_heave(case):
    """The BEM's own excitation and damping: Haskind-type relation for axisymmetric modes
    in finite depth, B = k / (4 rho g V_g) |X|^2, V_g = (w / 2k)(1 + 2kh / sinh 2kh), float
    heave within 3 % below 9 rad/s (measured: 2.5 % for case M at 6.8 rad/s; this is the
    mesh error that `haskind_excitation` removes).
    """
    ds = reference_database(case)
    c = _haskind_factor(ds, case)
    sel = ds.sel(radiating_dof="float_heave", influenced_dof="float_heave")
    x = sel["excitation_force_bem"].sel(wave_direction=0.0).values
    b = sel["radiation_damping"].values
    rel = np.abs(c * np.abs(x) ** 2 - b) / b
    band = ds.omega.values < 9.0
    assert rel[band].max() < 0.03, float(rel[band].max())


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_haskind_excitation_is_consistent_with_the_damping(case):
    """`haskind_excitation`: the BEM damping is of rank one, as axisymmetric radiation must
    be (|lambda_2| / lambda_1 < 5e-5; measured at most 1.7e-5 for U at 13 rad/s, 3.5e-6 for
    M, 1.3e-6 for L; it puts B on the edge of the semi-definite cone, README Radiation), c Re(X_i
    conj X_j) misses B by no more than the rest of its spectrum, and the correction is a
    mesh error: |X| of the float within 3 % below 12 rad/s (measured 2.1 %), the phase of
    every mode whose damping is above the BEM's noise (B_ii > 10 max |lambda_n>=2|) moved by
    less than 2 deg (measured 1.56 deg)."""
    ds = reference_database(case)
    c = _haskind_factor(ds, case)
    names = list(ds["radiating_dof"].values)
    b = _matrices(ds, "radiation_damping")
    b = 0.5 * (b + b.transpose(0, 2, 1))
    lam = np.linalg.eigvalsh(b)
    assert np.all(np.abs(lam[:, -2]) <= 5e-5 * lam[:, -1]), float(
        (np.abs(lam[:, -2]) / lam[:, -1]).max())
    x = ds["excitation_force"].sel(wave_direction=0.0, influenced_dof=names).transpose(
        "omega", "influenced_dof").values
    bh = c[:, None, None] * np.real(x[:, :, None] * np.conj(x[:, None, :]))
    # implementation: c Re(X_i conj X_j) = lambda_1 v_1i v_1j, so it misses B by at most the
    # spectral norm of the rest, max_(n >= 2) |lambda_n|
    rest = np.max(np.abs(lam[:, :-1]), axis=1)
    assert np.all(np.abs(bh - b).max(axis=(1, 2)) <= 1.001 * rest + 1e-12 * lam[:, -1])
    fh = names.index("float_heave")
    x_bem = ds["excitation_force_bem"].sel(wave_direction=0.0, influenced_dof="float_heave")
    band = ds.omega.values < 12.0
    ratio = np.abs(x[:, fh]) / np.abs(x_bem.values)
    assert np.all(np.abs(ratio[band] - 1) < 0.03), float(np.abs(ratio[band] - 1).max())
    xb = ds["excitation_force_bem"].sel(wave_direction=0.0, influenced_dof=names).transpose(
        "omega", "influenced_dof").values
    above = np.einsum("wii->wi", b) > 10 * rest[:, None]
    dphase = np.abs(np.angle(x[above] / xb[above], deg=True))
    dphase = np.minimum(dphase, 180 - dphase)  # the sign of a basis mode is a convention
    assert dphase.max() < 2.0, float(dphase.max())
    # idempotent, and only for the paper convention
    assert hydro.haskind_excitation(ds) is ds
    with pytest.raises(ValueError, match="time_convention"):
        hydro.haskind_excitation(reference_database(case, convention="capytaine"))


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_infinite_frequency_limit_of_deep_modes(case):
    """Deep-water A_inf equals the finite-depth A(w_max) for the cylinder and the bag modes.

    At w = 14 rad/s (k = 20 /m) every bag node and the cylinder are deeper than 0.9 m, so
    exp(-2 k |z|) < 3e-16: their added mass has reached the rigid-free-surface limit,
    whatever the depth. Every entry of the block of cylinder_heave, bag_r_* and bag_z_*
    (31 x 31), each by its own size sqrt(A_inf_ii A_inf_jj): measured at most 1.7e-3 (L,
    deflated) to 2.7e-3 (U, bag_z_12) on the committed databases, bound 1e-2 (the finite
    and the infinite depth Green functions on the same panels). Modes with A_inf_ii = 0 (the
    collapsed fabric of the deflated bag: bag_z_*) must have no added mass at w_max either.
    """
    ds = reference_database(case)
    names = [n for n in ds["radiating_dof"].values
             if n == "cylinder_heave" or n.startswith(("bag_r_", "bag_z_"))]
    assert len(names) == ds.sizes["radiating_dof"] - 1  # all but float heave
    sel = dict(radiating_dof=names, influenced_dof=names)
    a_max = ds["added_mass"].isel(omega=-1).sel(**sel).values
    a_inf = ds["added_mass_inf"].sel(**sel).values
    d = np.abs(np.diag(a_inf))
    geo = np.sqrt(np.outer(d, d))
    resolved = geo > 0
    assert resolved[0, 0] and resolved.sum() >= 16**2  # the cylinder and the bag_r modes
    rel = np.abs(a_max - a_inf)[resolved] / geo[resolved]
    assert rel.max() < 1e-2, float(rel.max())
    assert np.all(np.abs(a_max[~resolved]) < 1e-9 * np.abs(a_inf).max())


def test_to_paper_convention_conjugates_once():
    ds = reference_database("M", convention="capytaine")
    paper = hydro.to_paper_convention(ds)
    assert np.array_equal(paper["excitation_force"].values,
                          np.conj(ds["excitation_force"].values))
    assert np.array_equal(paper["added_mass"].values, ds["added_mass"].values)
    with pytest.raises(ValueError, match="time_convention"):
        hydro.to_paper_convention(paper)


def test_deflated_natural_period_from_database():
    """Closing the calibration: T = 2 pi sqrt((M + A33(w)) / C33) = 1.17 +- 0.03 s."""
    ds = reference_database("deflated")
    eq = solve_equilibrium("deflated")
    period = hydro.rigid_device_heave_period(eq, ds)
    assert period == pytest.approx(1.17, abs=0.03)
    # the root satisfies its own equation on the interpolated added mass
    w, a33 = hydro.rigid_heave_added_mass(ds)
    mass = eq.device.float_body.mass + eq.device.cylinder.mass
    c33 = eq.device.water.rho_g * math.pi * (eq.device.float_body.tan_alpha * eq.draught) ** 2
    a_n = np.interp(2 * math.pi / period, w, a33)
    assert period == pytest.approx(2 * math.pi * math.sqrt((mass + a_n) / c33), rel=2e-3)
    assert hydro.rigid_device_heave_period(solve_equilibrium("M"), reference_database("M")) is None


def test_rigid_heave_resonance_on_known_added_mass():
    """C = w0^2 (M + A(w0)): exact for constant A, and for A = a1 w (a cubic in w0)."""
    w = np.linspace(2.0, 10.0, 17)
    mass, c33 = 20.0, 1600.0
    w0 = hydro.rigid_heave_resonance(w, np.full(w.size, 5.0), mass, c33)
    assert w0 == pytest.approx(8.0, rel=1e-13)  # sqrt(1600 / 25)
    # A = 2 w is reproduced exactly by the cubic spline: 2 w0^3 + 20 w0^2 = 1600
    w0 = hydro.rigid_heave_resonance(w, 2.0 * w, mass, c33)
    assert 2 * w0**3 + mass * w0**2 == pytest.approx(c33, rel=1e-12)
    with pytest.raises(ValueError, match=r"outside the frequencies 2..10 rad/s"):
        hydro.rigid_heave_resonance(w, np.zeros(w.size), mass, 1.0)
    with pytest.raises(ValueError, match=r"mass = 0.0: must be finite and > 0 \[kg\]"):
        hydro.rigid_heave_resonance(w, np.zeros(w.size), 0.0, c33)
    with pytest.raises(ValueError, match=r"stiffness = -1.0: must be finite and > 0"):
        hydro.rigid_heave_resonance(w, np.zeros(w.size), mass, -1.0)
    with pytest.raises(ValueError, match=r"omegas \(17 values from 10 to 2\): must be 1-D"):
        hydro.rigid_heave_resonance(w[::-1], np.zeros(w.size), mass, c33)
    with pytest.raises(ValueError, match=r"added_mass: shape \(3,\) must match omegas"):
        hydro.rigid_heave_resonance(w, np.zeros(3), mass, c33)


def test_cache_reuses_matching_hash(tmp_path, monkeypatch):
    """load_or_compute reads a file whose content hash matches and never calls the BEM."""
    eq = solve_equilibrium("M")
    raw = reference_database("M", convention="capytaine")
    path = hydro.cache_path(eq, cache_dir=tmp_path)
    hydro.save_database(raw, path)

    def no_bem(*args, **kwargs):
        raise AssertionError("BEM called despite a matching cache")

    monkeypatch.setattr(hydro, "compute_database", no_bem)
    ds = hydro.load_or_compute(eq, cache_dir=tmp_path)
    assert ds.attrs["from_cache"] == 1 and ds.attrs["time_convention"] == hydro.PAPER_CONVENTION
    other = hydro.content_hash(eq, hydro.default_omegas()[:-1], {"n_sectors": 48})
    assert other != raw.attrs["content_hash"]


def test_bad_frequencies_rejected():
    with pytest.raises(ValueError, match="omegas"):
        hydro._check_omegas([0.0, 1.0])
    with pytest.raises(ValueError, match="omegas"):
        hydro._check_omegas([2.0, 1.0])


def _hemisphere_body(radius, n_sectors=48, n_meridian=24):
    import capytaine as cpt

    theta = np.linspace(0.0, math.pi / 2, n_meridian + 1)  # from the waterline down
    mesh = bm.revolve_polyline(radius * np.cos(theta), -radius * np.sin(theta), n_sectors,
                               part=bm.PART_FLOAT, name="hemisphere")
    lid = bm.lid_mesh(radius, n_sectors=n_sectors, panel_size=radius / 12)
    heave = np.tile([0.0, 0.0, 1.0], (mesh.nb_faces, 1))
    return cpt.FloatingBody(mesh=mesh, dofs={"heave": heave}, lid_mesh=lid), mesh


@pytest.mark.integration
def test_hemisphere_infinite_frequency_added_mass():
    """Analytic reference: heaving floating hemisphere, w -> inf, deep water.

    At infinite frequency the free surface is phi = 0. The heave dipole of a sphere in
    unbounded fluid, phi = -U a^3 cos(theta) / (2 r^2), vanishes on z = 0, so it is the exact
    solution and A_inf = half the sphere's added mass = rho pi a^3 / 3, i.e. the high-frequency
    limit 0.5 of the coefficient A / (rho 2 pi a^3 / 3) tabulated by Hulme (1982, J. Fluid
    Mech. 121, 443-463). Constant flat panels converge slowly at the waterline: measured
    errors +2.5 % (24 x 12 panels), +1.7 % (48 x 24), +1.0 % (96 x 48); the test asks for
    < 2.5 % at 48 x 24 and a smaller error on the finer mesh.
    """
    radius, rho = 1.0, 1000.0
    exact = rho * math.pi * radius**3 / 3
    errors = []
    for n_sectors, n_meridian in ((24, 12), (48, 24)):
        body, mesh = _hemisphere_body(radius, n_sectors, n_meridian)
        ds = hydro.solve_body(body, [1.0], rho=rho, g=9.81, water_depth=np.inf,
                              progress=False)
        a_inf = float(ds["added_mass_inf"].sel(radiating_dof="heave", influenced_dof="heave"))
        errors.append(abs(a_inf / exact - 1))
    assert errors[1] < 0.025 and errors[1] < errors[0]
    # the same mesh builder's displaced volume (2/3 pi a^3 times the faceting factor)
    assert bm.enclosed_volume(mesh) == pytest.approx(2 / 3 * math.pi * radius**3, rel=0.01)


@pytest.mark.slow
def test_hemisphere_energy_relation_deep_water():
    """Deep-water heave of the hemisphere: B = k |X|^2 / (4 rho g V_g), V_g = g / (2 w)."""
    radius, rho, g = 1.0, 1000.0, 9.81
    body, _ = _hemisphere_body(radius)
    omegas = np.sqrt(g * np.array([0.5, 1.0, 2.0]) / radius)  # Ka = 0.5, 1, 2
    ds = hydro.solve_body(body, omegas, rho=rho, g=g, water_depth=np.inf, progress=False,
                          with_inf=False)
    sel = ds.sel(radiating_dof="heave", influenced_dof="heave")
    k = omegas**2 / g
    x = sel["excitation_force"].sel(wave_direction=0.0).values
    b_energy = k / (4 * rho * g * (g / (2 * omegas))) * np.abs(x) ** 2
    assert np.allclose(sel["radiation_damping"].values, b_energy, rtol=0.02)


def entry_change(coarse, fine):
    """|M1_ij - M0_ij| / sqrt(|M1_ii M1_jj|) per entry (each pair of modes by its own size)."""
    d = np.abs(np.diagonal(fine, axis1=-2, axis2=-1))
    return np.abs(fine - coarse) / np.sqrt(d[..., :, None] * d[..., None, :])


@pytest.mark.slow
def test_mesh_convergence_case_m():
    """A, B of four representative modes at 4-10 rad/s, panels doubled: each entry moves by
    little against its own size (`entry_change`).

    Measured (2026-12-15, 3360 -> 6868 panels, 26 s of BEM): A at most 9.4e-3 (bag_z_08,
    diagonal), bound 0.03; B at most 5.4e-2 (cylinder-bag couplings; the cylinder's own
    damping 4.0e-2), bound 0.15, although the cylinder's B is only 2e-7 to 4e-6 of the
    float's and the bag modes' 8e-7 to 1e-4. The former check of B against the largest
    entry (2 % of max |B|, measured 0.1-0.2 %) could not see any of these entries.
    """
    import capytaine as cpt

    from bagwec.hydro import modes

    eq = solve_equilibrium("M")
    keep = ("float_heave", "cylinder_heave", "bag_r_08", "bag_z_08")
    out = []
    for res in (dict(n_sectors=48, panel_size=0.04, panels_per_element=2),
                dict(n_sectors=68, panel_size=0.04 / math.sqrt(2), panels_per_element=3)):
        meshes = bm.meshes_from_equilibrium(eq, **res)
        hull = meshes.hull()
        dofs = modes.basis_modes(hull, meshes.nodes_r, meshes.nodes_z)
        body = cpt.FloatingBody(mesh=hull, dofs={k: dofs[k] for k in keep},
                                lid_mesh=meshes.lid)
        out.append((hull.nb_faces, hydro.solve_body(
            body, [4.0, 7.0, 10.0], rho=1000.0, g=9.81, water_depth=3.0, progress=False,
            with_inf=False)))
    (n0, coarse), (n1, fine) = out
    assert 1.8 < n1 / n0 < 2.3
    a0, a1 = _matrices(coarse, "added_mass"), _matrices(fine, "added_mass")
    b0, b1 = _matrices(coarse, "radiation_damping"), _matrices(fine, "radiation_damping")
    assert entry_change(a0, a1).max() < 0.03, entry_change(a0, a1).max(axis=0)
    assert entry_change(b0, b1).max() < 0.15, entry_change(b0, b1).max(axis=0)
    # the check sees the smallest entry: 20 % more cylinder damping fails it
    b_bad = b1.copy()
    b_bad[:, 1, 1] *= 1.2
    assert entry_change(b0, b_bad).max() >= 0.15


def test_hash_ignores_air_and_pto():
    """Cases that share the mean equilibrium (tanks, PTO tubes) share one database."""
    import dataclasses

    eq = solve_equilibrium("M")
    res = {"n_sectors": 48}
    omegas = hydro.default_omegas()
    other_pto = dataclasses.replace(eq.device, pto=dataclasses.replace(
        eq.device.pto, tube_resistance=2 * eq.device.pto.tube_resistance))
    same = dataclasses.replace(eq, device=other_pto)
    assert hydro.content_hash(same, omegas, res) == hydro.content_hash(eq, omegas, res)
    moved = dataclasses.replace(eq, draught=eq.draught + 1e-6)
    assert hydro.content_hash(moved, omegas, res) != hydro.content_hash(eq, omegas, res)


@pytest.mark.parametrize("case", REFERENCE_CASES)
def test_every_reference_case_finds_its_committed_database(case):
    """The equilibrium solved here (this machine's numpy and scipy) reaches the committed
    database by its content hash. It failed on 2026-12-24: a fresh install moved the bag
    nodes by 1e-16 m, the exact-bits hash missed every file and each command ran the BEM
    again (95 s for case M) or, with a read-only home, stopped."""
    eq = solve_equilibrium(case)
    path = hydro.reference_database_for(eq)
    assert path is not None and path.name == f"hydro_{case}.nc"


def test_hash_ignores_round_off_and_sees_a_real_change():
    """Nodes and draught moved by round-off (1e-15 of their size) keep the hash; 1e-9 m of
    draught changes it (ten significant digits)."""
    import dataclasses

    eq = solve_equilibrium("M")
    res = {"n_sectors": 48}
    omegas = hydro.default_omegas()
    key = hydro.content_hash(eq, omegas, res)
    noisy = dataclasses.replace(eq, nodes_r=np.asarray(eq.nodes_r) * (1 + 1e-15),
                                nodes_z=np.asarray(eq.nodes_z) * (1 - 1e-15),
                                draught=eq.draught * (1 + 1e-15))
    assert hydro.content_hash(noisy, omegas, res) == key
    assert hydro.content_hash(noisy, omegas, res, digits=None) != hydro.content_hash(
        eq, omegas, res, digits=None)  # the former rule, which the round-off broke
    moved = dataclasses.replace(eq, draught=eq.draught + 1e-9)
    assert hydro.content_hash(moved, omegas, res) != key


def test_rehash_checks_the_geometry_before_it_writes(tmp_path):
    """`rehash_database` gives a file made under the exact-bits rule today's hash, arrays
    untouched, and refuses a file whose geometry is not the equilibrium's."""
    import dataclasses
    import shutil

    import xarray as xr

    eq = solve_equilibrium("M")
    res = {"n_sectors": 48, "panel_size": 0.04, "panels_per_element": 2}
    res = hydro._resolution(res["n_sectors"], res["panel_size"], res["panels_per_element"])
    path = shutil.copy(reference_path("M"), tmp_path / "hydro_M.nc")
    with xr.open_dataset(path) as raw:
        old = raw.load()
    own = dataclasses.replace(eq, nodes_r=old["bag_node_r"].values,
                              nodes_z=old["bag_node_z"].values,
                              draught=float(old.attrs["equilibrium_draught"]))
    old.attrs["content_hash"] = hydro.content_hash(own, old["omega"].values, res, digits=None)
    old.to_netcdf(tmp_path / "legacy.nc")
    key = hydro.rehash_database(tmp_path / "legacy.nc", eq)
    assert key == hydro.content_hash(eq, hydro.default_omegas(), res)
    with xr.open_dataset(tmp_path / "legacy.nc") as new:
        assert new.attrs["content_hash"] == key
        np.testing.assert_array_equal(new["radiation_damping"].values,
                                      old["radiation_damping"].values)
    other = dataclasses.replace(eq, draught=eq.draught + 1e-6)
    with pytest.raises(ValueError, match="differ from the equilibrium by 1e-06 m"):
        hydro.rehash_database(path, other)
    with pytest.raises(ValueError, match="not the exact-bits hash"):
        hydro.rehash_database(path, eq)  # already rehashed: not a legacy file


# --- corrupt databases: named, moved aside (cache) or refused (reference, file) ------------

def _write_raw(ds, path):
    """Write a capytaine-convention dataset as is (no check), like a damaged cache file."""
    import capytaine as cpt

    path.parent.mkdir(parents=True, exist_ok=True)
    cpt.export_dataset(str(path), ds, format="netcdf")
    return path


def _nan_database(case="M"):
    raw = reference_database(case, convention="capytaine")
    raw["radiation_damping"][3, 0, 0] = np.nan  # the content hash stays intact
    return raw


def _no_bem(*args, **kwargs):
    raise AssertionError("BEM called although the reference database matches")


@pytest.mark.parametrize("damage", ["nan", "truncated"])
def test_corrupt_cache_is_moved_aside_and_the_reference_used(damage, tmp_path, monkeypatch):
    """A cached database with NaN inside (hash intact) was returned as is (then "Singular
    matrix" later); a truncated one was recomputed silently. Both are now named in a
    warning, renamed *.corrupt and looked up again (here: the shipped reference)."""
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(hydro, "compute_database", _no_bem)
    eq = solve_equilibrium("M")
    path = hydro.cache_path(eq)
    assert path.parent == tmp_path / "hydro"
    if damage == "nan":
        _write_raw(_nan_database(), path)
        reason = r"radiation_damping has 1 non-finite values \(NaN or infinite\)"
    else:
        path.parent.mkdir(parents=True)
        path.write_bytes(reference_path("M").read_bytes()[:100_000])
        reason = r"cannot be read \(OSError: .*\): the file is truncated"
    with pytest.warns(hydro.CorruptDatabaseWarning,
                      match=rf"database {re.escape(str(path))}: {reason}.*moved aside to "
                            rf"{re.escape(str(path))}\.corrupt"):
        ds = hydro.load_or_compute(eq, progress=False)
    assert ds.attrs["database_origin"] == "reference"
    assert ds.attrs["database_path"] == str(reference_path("M"))
    assert not path.exists() and path.with_name(path.name + ".corrupt").is_file()


def test_corrupt_cache_is_recomputed(tmp_path, monkeypatch):
    """Without a reference database (other frequencies) the corrupt cache is recomputed."""
    eq = solve_equilibrium("M")
    omegas = hydro.default_omegas()[:-1]
    raw = reference_database("M", convention="capytaine").isel(omega=slice(0, -1))
    calls = []

    def stand_in(eq_, **kwargs):  # the BEM's result without the BEM
        calls.append(kwargs)
        return raw

    monkeypatch.setattr(hydro, "compute_database", stand_in)
    path = hydro.cache_path(eq, cache_dir=tmp_path, omegas=omegas)
    bad = raw.copy(deep=True)
    bad["added_mass_inf"][0, 0] = np.inf
    _write_raw(bad, path)
    with pytest.warns(hydro.CorruptDatabaseWarning, match="added_mass_inf has 1 non-finite"):
        ds = hydro.load_or_compute(eq, cache_dir=tmp_path, omegas=omegas, progress=False)
    assert len(calls) == 1 and ds.attrs["database_origin"] == "computed"
    assert path.is_file() and path.with_name(path.name + ".corrupt").is_file()
    assert np.all(np.isfinite(hydro.load_database(path)["added_mass_inf"].values))


def test_corrupt_reference_database_is_an_error_never_moved(tmp_path, monkeypatch):
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("BAGWEC_REFERENCE_DIR", str(tmp_path / "ref"))
    monkeypatch.setattr(hydro, "compute_database", _no_bem)
    ref = _write_raw(_nan_database(), tmp_path / "ref" / "hydro_M.nc")
    with pytest.raises(hydro.CorruptDatabaseError,
                       match=rf"reference database {re.escape(str(ref))}: radiation_damping "
                             r"has 1 non-finite values .* not moved: reinstall bagwec"):
        hydro.load_or_compute(solve_equilibrium("M"), progress=False)
    assert ref.is_file() and not ref.with_name("hydro_M.nc.corrupt").exists()
    ref.write_bytes(b"not a netCDF file")
    with pytest.raises(hydro.CorruptDatabaseError, match=rf"reference database "
                       rf"{re.escape(str(ref))}: cannot be read"):
        hydro.load_or_compute(solve_equilibrium("M"), progress=False)


def test_database_file_with_nan_is_refused_by_the_cli(tmp_path, capsys):
    """``--database FILE`` with NaN inside: exit 2 naming the file (was "Singular matrix")."""
    from bagwec.cli.main import main

    path = _write_raw(_nan_database(), tmp_path / "db.nc")
    assert main(["rao", str(scenario_path("M")), "--database", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"database {path}: radiation_damping has 1 non-finite values" in err
    assert path.is_file()


@pytest.mark.integration
def test_cli_shows_the_corrupt_cache_warning(tmp_path):
    """``bagwec hydro`` on a corrupt cache: the warning is on stderr, the run goes on."""
    eq = solve_equilibrium("M")
    path = _write_raw(_nan_database(), hydro.cache_path(eq, cache_dir=tmp_path / "hydro"))
    code = "import sys; from bagwec.cli.main import main; sys.exit(main(sys.argv[1:]))"
    env = {**os.environ, "BAGWEC_CACHE_DIR": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-c", code, "hydro", str(scenario_path("M")),
                           "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "CorruptDatabaseWarning" in proc.stderr and str(path) in proc.stderr
    assert json.loads(proc.stdout)["database"] == str(reference_path("M"))
