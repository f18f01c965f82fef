"""Capytaine BEM database of the device: A(w), B(w), X(w), A_inf, netCDF cache, convention.

The wetted meshes (``bagwec.hydro.mesh``) of float, bag and cylinder share one rotation
symmetry and are joined into one hull (what ``capytaine.Multibody`` would do) carrying the
2N basis modes of ``bagwec.hydro.modes`` as generalized dofs on the whole hull; the
waterplane lid is attached to that single body (the workaround for the 3.0.0
Multibody-with-one-lid bug: a Multibody where exactly one body has a symmetric lid raises a
TypeError). Green function: Delhommeau with the deterministic "fortran" Prony decomposition
in finite depth (3 m).

Frequencies (``default_omegas``): 47 values from 0.3 rad/s (kh = 0.17 at 3 m; the fortran
Prony fails at omega = 0) to 14 rad/s: step 0.3 rad/s to 3 rad/s, 0.2 rad/s over the float
heave peak of B (3.2-8 rad/s), 0.5 rad/s to 14 rad/s. The float is a surface-piercing cone
with a flared waterline, so its heave damping does NOT decay exponentially: it falls
algebraically, about as omega^-1.3 above 8 rad/s (41 % of its peak at 14 rad/s for case M).
14 rad/s is the limit of the mesh (wavelength 0.31 m, 8 meridian panels per wavelength on the
float; the energy relation for float heave holds within 2.5 % below 9 rad/s and degrades to
2-8 % at 14 rad/s), so the tail beyond 14 rad/s must be extrapolated by the radiation fit
(B ~ omega^-p) and A_inf is given separately. The count keeps the case M
database (32 modes) near the 120 s target on 2 cores.

Infinite frequency: A_inf is computed in DEEP water (omega = inf, depth = inf). The finite
depth omega = inf solve only works with capytaine's "python" Prony method, which is
randomised (3.3 % scatter of the float's A_inf between solver instances); the deep-water
solve is deterministic, and at kh >= 5 the finite-depth and deep-water A(w) agree to about
0.1 %: the seabed (more than 1 m below the device bottom) does not affect the high-frequency
limit at the tolerance of the state-space fit. ``tests/hydro/test_bem.py`` checks that the deep
cylinder's A(14 rad/s) equals the deep-water A_inf within 1 %; the float's A(w) approaches
its A_inf only algebraically (A33(14) is about 17 % below A_inf), like its damping.

Solver: all radiation problems and the diffraction problem of one frequency share the
influence matrices; ``_solve_same_frequency`` solves them in one batched block-circulant solve
(equal to capytaine's per-problem ``solve`` to 3e-16, about 10 times faster for 2N = 32).

Time convention: capytaine computes with e^{-i w t}; the stored netCDF files keep it
(attribute ``time_convention``). ``to_paper_convention`` is the one function that converts to
the paper's x(t) = Re(X e^{+i w t}) by conjugating the complex variables; ``load_database`` and
``load_or_compute`` return the paper convention.

Excitation: ``load_database`` and ``load_or_compute`` return the excitation made consistent
with the BEM damping by the Haskind relation (``haskind_excitation``: the damping is the
better converged of the two on these meshes); the BEM's own is ``excitation_force_bem``.
Stored files keep the BEM's values, so the conversion is redone on every load.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import os
import time
import warnings
from pathlib import Path

import numpy as np

from bagwec.config import paths
from bagwec.hydro import dispersion as bdispersion
from bagwec.hydro import mesh as bmesh
from bagwec.hydro import modes as bmodes

#: Bump when the database computation changes in a way that alters results.
HYDRO_CODE_VERSION = "bagwec-hydro-1"
CAPYTAINE_CONVENTION = "exp(-i omega t) (capytaine)"
PAPER_CONVENTION = "exp(+i omega t) (paper)"
OMEGA_MIN_SAFE = 0.15  # [rad/s] the fortran Prony kills the process at omega = 0

#: long_name and units of every variable and coordinate of the database.
VARIABLE_ATTRS = {
    "omega": ("angular frequency", "rad/s"),
    "period": ("wave period", "s"),
    "freq": ("frequency", "Hz"),
    "wavenumber": ("wave number", "rad/m"),
    "wavelength": ("wave length", "m"),
    "wave_direction": ("incident wave direction", "rad"),
    "added_mass": ("added mass in the basis modes", "kg"),
    "radiation_damping": ("radiation damping in the basis modes", "kg/s"),
    "excitation_force": ("wave excitation force per unit incident amplitude (as computed by "
                         "the BEM in a stored file; from the damping by Haskind once loaded: "
                         "see the attribute excitation_method)", "N/m"),
    "excitation_force_bem": ("wave excitation force (Froude-Krylov + diffraction) of the BEM, "
                             "per unit incident amplitude", "N/m"),
    "Froude_Krylov_force": ("Froude-Krylov force per unit incident amplitude", "N/m"),
    "diffraction_force": ("diffraction force per unit incident amplitude", "N/m"),
    "added_mass_inf": ("added mass at infinite frequency (deep water)", "kg"),
    "bag_node_r": ("radius of the bag nodes at the mean equilibrium", "m"),
    "bag_node_z": ("elevation of the bag nodes at the mean equilibrium", "m"),
}
COMPLEX_VARIABLES = ("excitation_force", "Froude_Krylov_force", "diffraction_force",
                     "excitation_force_bem")
#: ``excitation_method`` of a database whose excitation is `haskind_excitation`'s.
EXCITATION_METHOD = ("Haskind: |X| from the principal mode of the BEM damping, phase of the BEM "
                     "excitation (bagwec.hydro.bem.haskind_excitation)")
#: The coefficients every database must hold, finite: A(w), B(w), X(w), A_inf.
COEFFICIENT_VARIABLES = ("added_mass", "radiation_damping", "excitation_force",
                         "added_mass_inf")


class CorruptDatabaseError(ValueError):
    """A database file that cannot be read, lacks a coefficient or holds NaN / infinities."""


class CorruptDatabaseWarning(UserWarning):
    """A corrupt cached database was moved aside and the database looked up again."""


def default_omegas() -> np.ndarray:
    """Default frequency list [rad/s] (47 values, see the module docstring).

    0.3..3.0 step 0.3, 3.2..8.0 step 0.2, 8.5..14 step 0.5.
    """
    parts = [np.arange(0.3, 3.0 + 1e-9, 0.3), np.arange(3.2, 8.0 + 1e-9, 0.2),
             np.arange(8.5, 14.0 + 1e-9, 0.5)]
    return np.round(np.concatenate(parts), 10)


def _check_omegas(omegas) -> np.ndarray:
    omegas = np.asarray(omegas, dtype=float)
    if omegas.ndim != 1 or omegas.size == 0:
        raise ValueError(f"omegas shape {omegas.shape}: must be a non-empty 1-D array")
    if not np.all(np.isfinite(omegas)) or omegas.min() < OMEGA_MIN_SAFE:
        raise ValueError(f"omegas min = {omegas.min()!r} rad/s: must be finite and >= "
                         f"{OMEGA_MIN_SAFE} rad/s (finite-depth Green function)")
    if np.any(np.diff(omegas) <= 0):
        raise ValueError("omegas: must be strictly increasing")
    return omegas


def _solver():
    cpt = bmesh.import_capytaine()

    return cpt.BEMSolver(green_function=cpt.Delhommeau(
        finite_depth_prony_decomposition_method="fortran"))


def device_body(meshes: bmesh.DeviceMeshes):
    """Capytaine body of the whole device: joined hull, 2N basis-mode dofs, waterplane lid."""
    cpt = bmesh.import_capytaine()

    hull = meshes.hull()
    dofs = bmodes.basis_modes(hull, meshes.nodes_r, meshes.nodes_z)
    return cpt.FloatingBody(mesh=hull, dofs=dofs, lid_mesh=meshes.lid, name="device")


def _flatten(prefix: str, obj, out: dict) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            _flatten(key + "_", value, out)
        elif value is None:
            out[key] = "none"
        elif isinstance(value, bool):
            out[key] = int(value)
        elif isinstance(value, (int, float, str)):
            out[key] = value
        else:
            out[key] = str(value)


def _equilibrium_inputs(eq) -> dict:
    """Device, case and equilibrium numbers that define the database (netCDF-safe attrs)."""
    attrs: dict = {}
    _flatten("device_", eq.device, attrs)
    case = getattr(eq, "case", None)
    if case is not None and dataclasses.is_dataclass(case):
        _flatten("case_", case, attrs)
    for name in ("draught", "bag_volume", "pressure"):
        value = getattr(eq, name, None)
        if value is not None:
            attrs[f"equilibrium_{name}"] = float(value)
    return attrs


def _geometry_inputs(eq) -> dict:
    """Device parameters the BEM depends on: water, float, bag, cylinder (not air, PTO)."""
    out: dict = {}
    for name in ("water", "float_body", "bag", "cylinder"):
        _flatten(f"{name}_", getattr(eq.device, name), out)
    return out


#: Significant digits of every number in the content hash. The statics solve moves the bag
#: nodes and the draught by round-off (1e-16 m, measured between numpy / scipy releases),
#: which must not make the committed databases unreachable; ten digits are far below any
#: change the BEM sees (a node moved by 1e-10 of its size).
HASH_DIGITS = 10


def _hash_number(x, digits):
    """The number as the hash sees it: ``digits`` significant digits (None: its exact bits)."""
    x = float(x)
    return x.hex() if digits is None else f"{x:.{digits - 1}e}"


def content_hash(eq, omegas, resolution: dict, *, digits: int | None = HASH_DIGITS) -> str:
    """SHA-256 of everything that defines the database [hex].

    Water, float, bag and cylinder parameters, bag nodes, draught, frequency list, mesh
    resolution, the versions of the mode definition and of this module, and the capytaine
    version. The case (air tanks, PTO) and the air/PTO parameters do not enter: cases with
    the same mean equilibrium share one database. Every number enters with HASH_DIGITS
    significant digits, so that round-off in the equilibrium does not change the hash
    (``digits=None``: the exact bits, the rule of the databases made before 2026-12-24,
    which `rehash_database` checks before it writes the new hash).
    """
    cpt = bmesh.import_capytaine()

    def num(x):
        return _hash_number(x, digits)

    inputs = _geometry_inputs(eq)
    if digits is not None:
        inputs = {k: num(v) if isinstance(v, float) else v for k, v in inputs.items()}
    payload = {
        "inputs": inputs,
        "nodes_r": [num(x) for x in np.asarray(eq.nodes_r, dtype=float)],
        "nodes_z": [num(x) for x in np.asarray(eq.nodes_z, dtype=float)],
        "draught": num(eq.draught),
        "omegas": [num(x) for x in np.asarray(omegas, dtype=float)],
        "resolution": {k: resolution[k] for k in sorted(resolution)},
        "modes": bmodes.MODE_DEFINITION_VERSION,
        "code": HYDRO_CODE_VERSION,
        "capytaine": cpt.__version__,
    }
    text = json.dumps(payload, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def rehash_database(path, eq) -> str:
    """Give a database file made before 2026-12-24 the content hash of today's rule.

    The file's stored hash must be the exact-bits hash of ``eq`` with the file's own bag
    nodes and draught (``bag_node_r``, ``bag_node_z``, ``equilibrium_draught``): then the
    database was computed for this geometry and ``eq`` differs from it by round-off only
    (checked: nodes and draught within 1e-12 m). Its frequencies and mesh resolution are
    the file's own. Rewrites the file (`save_database`, arrays untouched) with the new
    ``content_hash`` and returns it. Raises ValueError naming what does not match.
    """
    import xarray as xr

    path = Path(path)
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    nodes_r, nodes_z = ds["bag_node_r"].values, ds["bag_node_z"].values
    draught = float(ds.attrs["equilibrium_draught"])
    shift = max(float(np.abs(nodes_r - np.asarray(eq.nodes_r)).max()),
                float(np.abs(nodes_z - np.asarray(eq.nodes_z)).max()),
                abs(draught - float(eq.draught)))
    if shift > 1e-12:
        raise ValueError(f"{path}: its bag nodes or draught differ from the equilibrium by "
                         f"{shift:.3g} m (more than round-off, 1e-12 m): compute it again")
    omegas = ds["omega"].values
    res = _resolution(int(ds.attrs["mesh_n_sectors"]), float(ds.attrs["mesh_panel_size"]),
                      int(ds.attrs["mesh_panels_per_element"]))
    own = dataclasses.replace(eq, nodes_r=nodes_r, nodes_z=nodes_z, draught=draught)
    if content_hash(own, omegas, res, digits=None) != ds.attrs.get("content_hash"):
        raise ValueError(f"{path}: its content hash is not the exact-bits hash of this "
                         "equilibrium with its own nodes: it was not made for this geometry")
    key = content_hash(eq, omegas, res)
    ds.attrs["content_hash"] = key
    tmp = path.with_name(path.name + ".tmp")
    ds.to_netcdf(tmp)
    tmp.replace(path)
    return key


def _set_variable_attrs(ds):
    for name, (long_name, units) in VARIABLE_ATTRS.items():
        if name in ds.variables:
            ds[name].attrs.update(long_name=long_name, units=units)
    return ds


def _resolution(n_sectors, panel_size, panels_per_element) -> dict:
    return {"n_sectors": int(n_sectors), "panel_size": float(panel_size),
            "panels_per_element": int(panels_per_element)}


@contextlib.contextmanager
def _quiet_capytaine(level=logging.ERROR):
    """Raise the capytaine logger level for the duration of a sweep."""
    logger = logging.getLogger("capytaine")
    old = logger.level
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.setLevel(old)


def _solve_same_frequency(solver, problems, opts):
    """Solve problems sharing body, frequency and depth with one matrix build, all at once.

    For a rotation-symmetric mesh the influence matrices S, K are block circulant; like
    capytaine's own solver (``BlockCirculantMatrix.solve``) they are block-diagonalised by an
    FFT over the sectors, K_hat = fft(K_blocks), and
        sigma = ifft(K_hat^-1 fft(b)),  phi = S sigma = ifft(S_hat fft(sigma)),
    here for all right-hand sides b (one per problem) in one batched solve instead of one
    capytaine solve per problem (the per-problem matrix-vector products dominated the time).
    Pressure p = i w rho phi on the hull; forces by ``body.integrate_pressure``.
    Falls back to capytaine's ``solver.solve`` for non-circulant matrices.
    """
    bmesh.import_capytaine()
    from capytaine.tools.block_circulant_matrices import BlockCirculantMatrix

    first = problems[0]
    body = first.body
    mesh = body.mesh_including_lid
    with solver.timer(step="Green function"):
        S, K = solver.engine.build_matrices(
            mesh, mesh, free_surface=first.free_surface, water_depth=first.water_depth,
            wavenumber=first.wavenumber, adjoint_double_layer=True,
            diagonal_term_in_double_layer=True)
    if not (isinstance(K, BlockCirculantMatrix) and isinstance(S, BlockCirculantMatrix)
            and all(isinstance(b, np.ndarray) for b in K.blocks)
            and all(isinstance(b, np.ndarray) for b in S.blocks)):
        return [solver.solve(pb, **opts) for pb in problems]
    from capytaine.tools.symbolic_multiplication import SymbolicMultiplication

    n = K.nb_blocks
    nb_faces = mesh.nb_faces
    conditions = [pb.boundary_condition for pb in problems]
    # at omega = inf capytaine keeps the factor omega of the radiation condition symbolic
    symbols = [bc.symbol if isinstance(bc, SymbolicMultiplication) else None
               for bc in conditions]
    rhs = np.column_stack([bc.value if isinstance(bc, SymbolicMultiplication) else bc
                           for bc in conditions]).astype(complex)
    rhs_hat = np.fft.fft(rhs.reshape(n, nb_faces // n, -1), axis=0)  # (n, faces/n, m)
    k_hat = np.fft.fft(np.asarray(K.blocks), axis=0)  # (n, faces/n, faces/n)
    s_hat = np.fft.fft(np.asarray(S.blocks), axis=0)
    sigma_hat = np.linalg.solve(k_hat, rhs_hat)
    potential = np.fft.ifft(s_hat @ sigma_hat, axis=0).reshape(nb_faces, -1)
    results = []
    for j, pb in enumerate(problems):
        phi = potential[:, j]
        if symbols[j] is not None:
            phi = SymbolicMultiplication(symbols[j], phi)
        pressure = 1j * pb.omega * pb.rho * phi
        forces = body.integrate_pressure(pressure[body.hull_mask])
        results.append(pb.make_results_container(forces))
    return results


def solve_body(body, omegas, *, rho: float, g: float, water_depth: float,
               progress: bool = True, with_inf: bool = True, description: str = "BEM"):
    """Radiation and diffraction of ``body`` over ``omegas``, assembled capytaine dataset.

    One loop over frequencies (tqdm progress bar); each frequency solves one radiation
    problem per dof and one diffraction problem (wave direction 0; the device is
    axisymmetric) on the same influence matrices. With ``with_inf`` the deep-water added
    mass at infinite frequency is added as ``added_mass_inf``. Any failed problem raises.
    """
    cpt = bmesh.import_capytaine()
    from tqdm import tqdm

    omegas = _check_omegas(omegas)
    solver = _solver()
    env = {"rho": rho, "g": g, "water_depth": water_depth}
    # the wavelength checks warn for every problem (deep finite depth, panel size): the
    # frequency range is chosen in this module, see its docstring
    opts = {"keep_details": False, "_check_wavelength": False}
    results = []
    with _quiet_capytaine():
        for omega in tqdm(omegas, desc=description, unit="omega", disable=not progress):
            problems = [cpt.RadiationProblem(body=body, radiating_dof=dof, omega=omega, **env)
                        for dof in body.dofs]
            problems.append(cpt.DiffractionProblem(body=body, wave_direction=0.0,
                                                   omega=omega, **env))
            results.extend(_solve_same_frequency(solver, problems, opts))
        ds = cpt.assemble_dataset(results, hydrostatics=False)
        if with_inf:
            inf_results = _solve_same_frequency(solver, [cpt.RadiationProblem(
                body=body, radiating_dof=dof, omega=np.inf, rho=rho, g=g,
                water_depth=np.inf) for dof in body.dofs], opts)
            ds_inf = cpt.assemble_dataset(inf_results, hydrostatics=False)
    if with_inf:
        ds["added_mass_inf"] = ds_inf["added_mass"].squeeze("omega", drop=True).drop_vars(
            [c for c in ("period", "freq", "wavenumber", "wavelength", "water_depth")
             if c in ds_inf["added_mass"].coords], errors="ignore")
    for name in ("added_mass", "radiation_damping", "excitation_force"):
        if name in ds and not np.all(np.isfinite(ds[name].values)):
            raise RuntimeError(f"BEM returned non-finite {name}")
    return ds


def compute_database(eq, *, omegas=None, n_sectors: int = bmesh.DEFAULT_N_SECTORS,
                     panel_size: float = bmesh.DEFAULT_PANEL_SIZE,
                     panels_per_element: int = bmesh.DEFAULT_PANELS_PER_ELEMENT,
                     progress: bool = True):
    """BEM database of an equilibrium, in capytaine's e^{-i w t} convention.

    Parameters
    ----------
    eq : bagwec.statics.chain.Equilibrium
        Mean equilibrium (nodes_r, nodes_z, draught, device, case).
    omegas : array_like, optional
        Frequencies [rad/s], default ``default_omegas()``.
    n_sectors, panel_size, panels_per_element
        Mesh resolution (see ``bagwec.hydro.mesh.device_meshes``).
    progress : bool
        Show a progress bar over frequencies.

    Returns
    -------
    xarray.Dataset
        dims omega, radiating_dof, influenced_dof, wave_direction; variables added_mass,
        radiation_damping, excitation_force, Froude_Krylov_force, diffraction_force,
        added_mass_inf, bag_node_r, bag_node_z; attrs: device/case/equilibrium parameters,
        mode definition, content hash, time convention, wall time.
    """
    omegas = default_omegas() if omegas is None else _check_omegas(omegas)
    resolution = _resolution(n_sectors, panel_size, panels_per_element)
    start = time.perf_counter()
    meshes = bmesh.meshes_from_equilibrium(eq, **resolution)
    body = device_body(meshes)
    water = eq.device.water
    ds = solve_body(body, omegas, rho=water.rho, g=water.g, water_depth=water.depth,
                    progress=progress, description=f"hydro {getattr(eq.case, 'name', '')}")
    ds["bag_node_r"] = ("bag_node", np.asarray(eq.nodes_r, dtype=float))
    ds["bag_node_z"] = ("bag_node", np.asarray(eq.nodes_z, dtype=float))
    ds = _set_variable_attrs(ds)
    ds.attrs.update(_equilibrium_inputs(eq))
    ds.attrs.update({f"mesh_{k}": v for k, v in resolution.items()})
    ds.attrs.update(
        mesh_nb_faces=int(body.mesh.nb_faces),
        mesh_lid_nb_faces=int(meshes.lid.nb_faces),
        mode_definition=bmodes.MODE_DEFINITION,
        mode_definition_version=bmodes.MODE_DEFINITION_VERSION,
        hydro_code_version=HYDRO_CODE_VERSION,
        added_mass_inf_method="deep water, omega = inf (see bagwec.hydro docstring)",
        green_function="Delhommeau, fortran Prony decomposition (finite depth)",
        content_hash=content_hash(eq, omegas, resolution),
        time_convention=CAPYTAINE_CONVENTION,
        wall_time_s=time.perf_counter() - start,
    )
    return ds


def to_paper_convention(ds):
    """Convert a database from capytaine's e^{-i w t} to the paper's e^{+i w t}.

    x(t) = Re(X_c e^{-i w t}) = Re(conj(X_c) e^{+i w t}), so the complex amplitudes
    (excitation, Froude-Krylov, diffraction) are conjugated; A and B are real and unchanged.
    With `to_capytaine_convention` (its inverse, for storing a database made in the paper's
    convention) the only places in bagwec that conjugate. Raises if ``ds`` is already
    converted.
    """
    return _convert(ds, CAPYTAINE_CONVENTION, PAPER_CONVENTION)


def to_capytaine_convention(ds):
    """The inverse of `to_paper_convention` (what `save_database` stores)."""
    return _convert(ds, PAPER_CONVENTION, CAPYTAINE_CONVENTION)


def _convert(ds, source: str, target: str):
    convention = ds.attrs.get("time_convention")
    if convention != source:
        raise ValueError(f"time_convention = {convention!r}: expected {source!r}")
    out = ds.copy()
    for name in COMPLEX_VARIABLES:
        if name in out:
            out[name] = np.conj(out[name])
            out[name].attrs.update(ds[name].attrs)
    out.attrs["time_convention"] = target
    return out

def haskind_excitation(ds):
    """The excitation made energy-consistent with the BEM damping (Haskind), paper convention.

    For modes that all radiate axisymmetric (m = 0) waves, as every basis mode here does, the
    far field of each radiation problem is one outgoing ring wave; energy conservation and
    the Haskind relation (Newman 1976) then tie the damping to the excitation:

        B_ij(w) = k / (4 rho g v_g) Re(X_i conj(X_j)),   v_g = (w / 2k)(1 + 2kh / sinh 2kh),

    so B is of rank one and the X_i share one phase (mod pi), and the power any motion of
    the modes can absorb is at most 1/8 X^H B^+ X = J / k (the lambda/2pi bound). The BEM
    solves of the same mesh do not meet it exactly: c |X|^2 exceeds B by up to 4 % at
    7-10 rad/s (case M, float heave; c = k / (4 rho g v_g)), and an optimal PTO turned that
    gap into a capture width of 1.024 lambda/2pi. Mesh refinement (``scripts/
    haskind_convergence.py``) shows which side is wrong: at 7 and 10 rad/s the float-heave
    B moves by 0.2-0.4 % from the default mesh to one with 9 times the panels, c |X|^2 by
    2.0-3.5 %, towards B; for the bag modes (median over the modes) B by 0.5-1.7 %, c |X|^2
    by 1.6-2.3 %. So the damping is kept and the excitation is taken from it:

        B = sum_n lambda_n v_n v_n^T (symmetric part, lambda_1 the largest),
        X = sqrt(lambda_1 / c) v_1 e^{i theta},  theta = arg(v_1^T X_BEM),

    the BEM's phase (the common phase of its X_i, to 1.5 deg) and the BEM's principal
    damping mode (lambda_2 / lambda_1 < 1e-4 at every frequency of the reference databases).
    Then X^H B^+ X / 8 = 1 / (8 c) = J / k exactly, whatever the PTO.

    Parameters
    ----------
    ds : xarray.Dataset
        Paper-convention database (``excitation_force`` over omega, influenced_dof and
        wave_direction; ``radiation_damping``; the water's density, gravity and depth as
        the attributes ``device_water_rho``, ``device_water_g``, ``device_water_depth``
        that `compute_database` writes, or capytaine's scalar coordinates ``rho``, ``g``,
        ``water_depth``).

    Returns
    -------
    xarray.Dataset
        A copy whose ``excitation_force`` is the Haskind excitation; the BEM's is kept as
        ``excitation_force_bem`` and the attribute ``excitation_method`` says so. A
        database already converted is returned as it is.
    """
    if ds.attrs.get("excitation_method") == EXCITATION_METHOD:
        return ds
    if "+i" not in str(ds.attrs.get("time_convention", "")):
        raise ValueError(f"haskind_excitation: time_convention = "
                         f"{ds.attrs.get('time_convention')!r}: must be the paper's")
    water = {}
    for attr, coord in (("device_water_rho", "rho"), ("device_water_g", "g"),
                        ("device_water_depth", "water_depth")):
        if attr in ds.attrs:
            water[coord] = float(ds.attrs[attr])
        elif coord in ds.coords and ds[coord].size == 1:
            water[coord] = float(ds[coord].values)
        else:
            raise CorruptDatabaseError(
                f"database lacks the water {coord!r} (attribute {attr!r} or capytaine's "
                f"coordinate {coord!r}) that the Haskind relation of its excitation needs")
    rho, g, depth = water["rho"], water["g"], water["water_depth"]
    w = ds["omega"].values.astype(float)
    k = bdispersion.wave_number(w, depth, g)
    c = k / (4.0 * rho * g * bdispersion.group_velocity(w, depth, g))
    out = ds.copy()
    fex = ds["excitation_force"]
    dofs = [str(d) for d in ds["radiating_dof"].values]
    b = ds["radiation_damping"].sel(influenced_dof=dofs, radiating_dof=dofs).transpose(
        "omega", "influenced_dof", "radiating_dof").values
    lam, vec = np.linalg.eigh(0.5 * (b + np.swapaxes(b, 1, 2)))
    lam1, v1 = np.maximum(lam[:, -1], 0.0), vec[:, :, -1]  # (n_w,), (n_w, n_dof)
    x_bem = fex.sel(influenced_dof=dofs)
    if "wave_direction" in x_bem.dims:
        x_bem = x_bem.transpose("omega", "wave_direction", "influenced_dof")
    else:
        x_bem = x_bem.transpose("omega", "influenced_dof").expand_dims("wave_direction", 1)
    xb = x_bem.values  # (n_w, n_dir, n_dof)
    projection = np.einsum("wd,wkd->wk", v1, xb)
    phase = np.exp(1j * np.angle(projection))  # the sign of v1 is absorbed here
    xh = np.sqrt(lam1 / c)[:, None, None] * v1[:, None, :] * phase[:, :, None]
    new = x_bem.copy(data=xh)
    if "wave_direction" not in fex.dims:
        new = new.isel(wave_direction=0, drop=True)
    out["excitation_force_bem"] = fex
    out["excitation_force"] = new.transpose(*fex.dims)
    out["excitation_force"].attrs.update(
        long_name="wave excitation force per unit incident amplitude, from the BEM damping "
                  "by the Haskind relation (bagwec.hydro.bem.haskind_excitation)",
        units="N/m")
    out["excitation_force_bem"].attrs.update(
        long_name="wave excitation force (Froude-Krylov + diffraction) of the BEM, per unit "
                  "incident amplitude", units="N/m")
    out.attrs["excitation_method"] = EXCITATION_METHOD
    return out


def save_database(ds, path) -> Path:
    """Write a capytaine-convention database to netCDF (complex split by capytaine)."""
    cpt = bmesh.import_capytaine()

    if ds.attrs.get("time_convention") != CAPYTAINE_CONVENTION:
        raise ValueError("save_database: store databases in capytaine's convention "
                         f"(time_convention = {ds.attrs.get('time_convention')!r})")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    cpt.export_dataset(str(tmp), ds, format="netcdf")
    os.replace(tmp, path)
    return path


def check_database(ds, path, *, require=COEFFICIENT_VARIABLES[:3]) -> None:
    """Check that a database holds finite coefficients.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or Path
        The file it was read from (named in the message).
    require : tuple of str
        Variables that must be present (A, B, X by default; a cached or reference database
        also needs ``added_mass_inf``). Every one of `COEFFICIENT_VARIABLES` present must be
        finite.

    Raises
    ------
    CorruptDatabaseError
        Naming the file, the variable and the number of non-finite values.
    """
    for name in require:
        if name not in ds:
            raise CorruptDatabaseError(f"database {path}: no variable {name!r} (must hold "
                                       f"{', '.join(require)})")
    for name in COEFFICIENT_VARIABLES:
        if name in ds:
            values = np.asarray(ds[name].values)
            bad = int(np.count_nonzero(~np.isfinite(values)))
            if bad:
                raise CorruptDatabaseError(f"database {path}: {name} has {bad} non-finite "
                                           f"values (NaN or infinite) of {values.size}: the "
                                           "file is corrupt")


def load_database(path, *, convention: str = "paper", check: bool = True):
    """Read a database written by ``save_database``.

    Parameters
    ----------
    path : str or Path
        netCDF file.
    convention : {"paper", "capytaine"}
        Return the paper's e^{+i w t} amplitudes (default) or the stored ones.
    check : bool
        Refuse a file that cannot be read or whose coefficients are missing or not finite
        (`check_database`); False to inspect a damaged file.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    CorruptDatabaseError
        (a ValueError) If ``check`` and the file is unreadable (e.g. truncated) or its A, B,
        X or A_inf hold NaN or infinities.
    """
    import xarray as xr
    bmesh.import_capytaine()
    from capytaine.io.xarray import merge_complex_values

    if convention not in ("paper", "capytaine"):
        raise ValueError(f"convention = {convention!r}: must be 'paper' or 'capytaine'")
    try:
        with xr.open_dataset(path) as raw:
            ds = merge_complex_values(raw.load())
    except FileNotFoundError:
        raise
    except (OSError, ValueError, KeyError, RuntimeError) as exc:
        if not check:
            raise
        raise CorruptDatabaseError(f"database {path}: cannot be read ({type(exc).__name__}: "
                                   f"{str(exc).splitlines()[0]}): the file is truncated or "
                                   "not a netCDF database") from exc
    if check:
        check_database(ds, path)
    ds = _set_variable_attrs(ds)
    return haskind_excitation(to_paper_convention(ds)) if convention == "paper" else ds


def cache_path(eq, *, cache_dir=None, omegas=None, n_sectors: int = bmesh.DEFAULT_N_SECTORS,
               panel_size: float = bmesh.DEFAULT_PANEL_SIZE,
               panels_per_element: int = bmesh.DEFAULT_PANELS_PER_ELEMENT) -> Path:
    """Cache file of an equilibrium: ``<cache_dir>/hydro_<case>_<hash12>.nc``.

    ``cache_dir`` defaults to ``bagwec.config.paths.cache_dir("hydro")``.
    """
    omegas = default_omegas() if omegas is None else _check_omegas(omegas)
    key = content_hash(eq, omegas, _resolution(n_sectors, panel_size, panels_per_element))
    name = getattr(getattr(eq, "case", None), "name", "device")
    cache_dir = paths.cache_dir("hydro") if cache_dir is None else Path(cache_dir)
    return cache_dir / f"hydro_{name}_{key[:12]}.nc"


def reference_dir() -> Path:
    """The reference BEM databases shipped in the package (``bagwec/hydro/data``)."""
    return Path(__file__).resolve().parent / "data"


def reference_database_dirs() -> list[Path]:
    """Folders of committed reference databases searched before computing.

    ``$BAGWEC_REFERENCE_DIR`` (if set), then the package's own `reference_dir`.
    """
    dirs = []
    if os.environ.get("BAGWEC_REFERENCE_DIR"):
        dirs.append(Path(os.environ["BAGWEC_REFERENCE_DIR"]))
    dirs.append(reference_dir())
    return dirs


def find_reference_database(key: str, name: str | None = None) -> Path | None:
    """A committed database whose content hash is ``key`` (its own case file first).

    Raises
    ------
    CorruptDatabaseError
        If a ``hydro_*.nc`` file of the reference folders cannot be read (named; the file
        is left where it is).
    """
    import xarray as xr

    for folder in reference_database_dirs():
        candidates = sorted(folder.glob("hydro_*.nc"))
        if name is not None:
            own = folder / f"hydro_{name}.nc"
            candidates = ([own] if own.exists() else []) + [c for c in candidates if c != own]
        for path in candidates:
            try:
                with xr.open_dataset(path) as ds:
                    if ds.attrs.get("content_hash") == key:
                        return path
            except (OSError, ValueError) as exc:
                raise CorruptDatabaseError(
                    f"reference database {path}: cannot be read ({type(exc).__name__}: "
                    f"{str(exc).splitlines()[0]}); not moved: reinstall bagwec or regenerate it "
                    "with scripts/make_reference_databases.py") from exc
    return None


def reference_database_for(eq, *, omegas=None, n_sectors: int = bmesh.DEFAULT_N_SECTORS,
                           panel_size: float = bmesh.DEFAULT_PANEL_SIZE,
                           panels_per_element: int = bmesh.DEFAULT_PANELS_PER_ELEMENT
                           ) -> Path | None:
    """The shipped reference database of an equilibrium (same content hash), else None."""
    omegas = default_omegas() if omegas is None else _check_omegas(omegas)
    key = content_hash(eq, omegas, _resolution(n_sectors, panel_size, panels_per_element))
    return find_reference_database(key, getattr(getattr(eq, "case", None), "name", None))


def load_or_compute(eq, *, cache_dir=None, progress: bool = True, use_cache: bool = True,
                    out=None, omegas=None, n_sectors: int = bmesh.DEFAULT_N_SECTORS,
                    panel_size: float = bmesh.DEFAULT_PANEL_SIZE,
                    panels_per_element: int = bmesh.DEFAULT_PANELS_PER_ELEMENT):
    """Database of an equilibrium from the cache if its content hash matches, else computed.

    Looked up in order: ``out`` or the cache file, the committed reference databases
    (`reference_database_dirs`), and only then computed with the BEM (and cached).

    A corrupt cache file (unreadable, e.g. truncated, or with NaN / infinite coefficients:
    `check_database`) is renamed ``<file>.corrupt`` with a `CorruptDatabaseWarning` naming
    it, and the lookup goes on (reference, then the BEM). A corrupt reference database is an
    error (`CorruptDatabaseError`), never moved.

    Returns
    -------
    ds : xarray.Dataset
        In the paper's e^{+i w t} convention; ``ds.attrs['database_path']`` is the file,
        ``ds.attrs['from_cache']`` 1 if it was reused and ``ds.attrs['database_origin']``
        "cache", "reference" (a database shipped in the package) or "computed".
    """
    omegas = default_omegas() if omegas is None else _check_omegas(omegas)
    res = _resolution(n_sectors, panel_size, panels_per_element)
    key = content_hash(eq, omegas, res)
    path = Path(out) if out is not None else cache_path(eq, cache_dir=cache_dir, omegas=omegas,
                                                         **res)
    cached = _cached_database(path, key, "cache") if use_cache else None
    if cached is not None:
        return cached
    if use_cache and out is None:
        ref = find_reference_database(key, getattr(getattr(eq, "case", None), "name", None))
        if ref is not None:
            try:
                ds = load_database(ref)
                check_database(ds, ref, require=COEFFICIENT_VARIABLES)
            except CorruptDatabaseError as exc:
                raise CorruptDatabaseError(
                    f"reference {exc}; not moved: reinstall bagwec or regenerate it with "
                    "scripts/make_reference_databases.py") from exc
            ds.attrs.update(database_path=str(ref), from_cache=1, database_origin="reference")
            return ds
    if out is None:  # the BEM takes minutes: a cache it cannot be kept in fails first
        paths.writable_cache_dir(path.parent)
    else:
        paths.writable_file(path, "database file")
    ds = compute_database(eq, omegas=omegas, progress=progress, **res)
    save_database(ds, path)
    ds = haskind_excitation(to_paper_convention(ds))
    ds.attrs.update(database_path=str(path), from_cache=0, database_origin="computed")
    return ds


def _cached_database(path: Path, key: str, origin: str):
    """The database cached at ``path`` if it is readable, complete and of content hash
    ``key`` (attrs ``database_path``, ``from_cache`` = 1, ``database_origin`` = ``origin``),
    else None; a corrupt file is moved aside (`_move_aside`)."""
    if not path.exists():
        return None
    try:
        cached = load_database(path)
        check_database(cached, path, require=COEFFICIENT_VARIABLES)
    except CorruptDatabaseError as exc:
        _move_aside(path, exc)
        return None
    if cached.attrs.get("content_hash") != key:
        return None
    cached.attrs.update(database_path=str(path), from_cache=1, database_origin=origin)
    return cached

def _move_aside(path: Path, error: CorruptDatabaseError) -> None:
    """Rename a corrupt cache file ``<file>.corrupt`` and warn (`CorruptDatabaseWarning`)."""
    aside = path.with_name(path.name + ".corrupt")
    try:
        os.replace(path, aside)
        where = f"moved aside to {aside}"
    except OSError as exc:
        where = f"could not be moved aside ({exc}); it will be overwritten"
    warnings.warn(f"{error}; {where}; looking the database up again (reference databases, "
                  "else the BEM)", CorruptDatabaseWarning, stacklevel=3)


def rigid_heave_added_mass(ds):
    """Added mass of the whole device in rigid heave, c^T A(w) c [kg] over omega.

    c = ``bagwec.hydro.modes.rigid_heave_combination`` (float_heave = cylinder_heave = bag_z = 1).
    """
    names = [str(n) for n in ds["radiating_dof"].values]
    c = bmodes.rigid_heave_combination(names)
    a = ds["added_mass"].sel(radiating_dof=names, influenced_dof=names).transpose(
        "omega", "influenced_dof", "radiating_dof").values  # (n_omega, n_dof, n_dof)
    return ds["omega"].values, np.einsum("i,wij,j->w", c, a, c)


def rigid_heave_resonance(omegas, added_mass, mass: float, stiffness: float) -> float:
    """Undamped heave resonance of a rigid body, C = w0^2 (M + A(w0)) [rad/s].

    The one solver of this equation in bagwec (the natural periods here are 2 pi / w0; the
    rigid reference of `bagwec.frequency.response` uses w0). A(w) is interpolated by a cubic
    spline on ``omegas``; the lowest root inside them is returned (brentq, xtol 1e-14).

    Parameters
    ----------
    omegas : array_like, shape (n,)
        Increasing angular frequencies of the added mass, n >= 2 [rad/s].
    added_mass : array_like, shape (n,)
        A(w) of the heave motion [kg].
    mass : float
        Moving mass M, > 0 [kg].
    stiffness : float
        Heave hydrostatic stiffness C, > 0 [N/m].

    Raises
    ------
    ValueError
        On bad input, or if there is no root inside the frequencies.
    """
    from scipy.interpolate import CubicSpline
    from scipy.optimize import brentq

    if not (mass > 0 and np.isfinite(mass)):
        raise ValueError(f"mass = {mass!r}: must be finite and > 0 [kg]")
    if not (stiffness > 0 and np.isfinite(stiffness)):
        raise ValueError(f"stiffness = {stiffness!r}: must be finite and > 0 [N/m]")
    w = np.asarray(omegas, dtype=float)
    a = np.asarray(added_mass, dtype=float)
    if w.ndim != 1 or w.size < 2 or not np.all(np.diff(w) > 0):
        got = f"{w.size} values from {w.flat[0]:g} to {w.flat[-1]:g}" if w.size else "none"
        raise ValueError(f"omegas ({got}): must be 1-D and increasing, at least 2 values "
                         "[rad/s]")
    if a.shape != w.shape:
        raise ValueError(f"added_mass: shape {a.shape} must match omegas {w.shape}")
    spline = CubicSpline(w, a)

    def residual(x):
        return stiffness - x**2 * (mass + spline(x))

    change = np.nonzero(np.diff(np.sign(residual(w))))[0]
    if change.size == 0:
        raise ValueError(f"rigid heave resonance outside the frequencies {w[0]:.3g}.."
                         f"{w[-1]:.3g} rad/s (M = {mass:g} kg, C = {stiffness:g} N/m)")
    i = int(change[0])
    return float(brentq(residual, w[i], w[i + 1], xtol=1e-14))


def rigid_heave_natural_period(ds, mass: float, c33: float) -> float:
    """Heave natural period of the device moving as one rigid body [s].

    T = 2 pi sqrt((M + A33(w)) / C33) with A33 = c^T A(w) c (``rigid_heave_added_mass``).

    Parameters
    ----------
    ds : xarray.Dataset
        Database (either convention: A is real).
    mass : float
        Total moving mass M [kg].
    c33 : float
        Heave hydrostatic stiffness C33 [N/m].
    """
    omegas, a33 = rigid_heave_added_mass(ds)
    return float(2.0 * np.pi / rigid_heave_resonance(omegas, a33, mass, c33))


def deflated_geometry(device, draught: float | None = None):
    """Bag nodes of the deflated bag (straight vertical tendons) and the draught [m].

    From ``bagwec.statics.chain.deflated_equilibrium`` (buoyancy balance with no air in the bag);
    ``draught`` overrides the statics draught (the nodes follow the pipe bottom).
    """
    from bagwec.statics.chain import deflated_equilibrium

    eq = deflated_equilibrium(device)
    if draught is None:
        return eq.nodes_r, eq.nodes_z, float(eq.draught)
    shift = float(draught) - eq.draught
    return eq.nodes_r, eq.nodes_z - shift, float(draught)


def deflated_natural_period(device, *, draught: float | None = None,
                            omegas=(4.8, 5.1, 5.4, 5.7, 6.0),
                            n_sectors: int = bmesh.DEFAULT_N_SECTORS,
                            panel_size: float = bmesh.DEFAULT_PANEL_SIZE,
                            panels_per_element: int = bmesh.DEFAULT_PANELS_PER_ELEMENT):
    """Heave natural period of the deflated device from a small rigid-heave BEM [s].

    The device (float + thin vertical tube + cylinder) moves as one rigid body: one dof, a
    uniform vertical translation of the whole hull (equal to c^T A c of the basis modes).
    M = float mass + cylinder mass, C33 = rho g pi (tan(alpha) d)^2 (cone waterplane),
    T = 2 pi sqrt((M + A33(w)) / C33) solved on the few ``omegas``.

    Returns
    -------
    period : float
        Natural period [s].
    info : dict
        ``draught`` [m], ``mass`` [kg], ``c33`` [N/m], ``omegas`` [rad/s], ``a33`` [kg].
    """
    cpt = bmesh.import_capytaine()

    nodes_r, nodes_z, d = deflated_geometry(device, draught)
    meshes = bmesh.device_meshes(device, nodes_r, nodes_z, d, n_sectors=n_sectors,
                                 panel_size=panel_size, panels_per_element=panels_per_element)
    hull = meshes.hull()
    heave = np.tile([0.0, 0.0, 1.0], (hull.nb_faces, 1))
    body = cpt.FloatingBody(mesh=hull, dofs={"rigid_heave": heave}, lid_mesh=meshes.lid)
    water = device.water
    ds = solve_body(body, omegas, rho=water.rho, g=water.g, water_depth=water.depth,
                    progress=False, with_inf=False)
    a33 = ds["added_mass"].sel(radiating_dof="rigid_heave",
                               influenced_dof="rigid_heave").values
    mass = device.float_body.mass + device.cylinder.mass
    c33 = water.rho * water.g * np.pi * (device.float_body.tan_alpha * d) ** 2
    period = float(2.0 * np.pi / rigid_heave_resonance(ds["omega"].values, a33, mass, c33))
    return period, {"draught": d, "mass": mass, "c33": c33,
                    "omegas": ds["omega"].values, "a33": a33}


def rigid_device_heave_period(eq, ds) -> float | None:
    """Heave natural period of a device that moves as one rigid body, else None [s].

    Only the deflated bag (``eq.bag_volume == 0``: straight vertical tendons, no air) makes the
    device one rigid body; then M = float mass + cylinder mass, C33 = rho g pi (tan(alpha) d)^2
    (cone waterplane) and T solves T = 2 pi sqrt((M + A33(2 pi / T)) / C33)
    (``rigid_heave_natural_period``).
    """
    if eq.bag_volume > 0:
        return None
    device = eq.device
    mass = device.float_body.mass + device.cylinder.mass
    c33 = device.water.rho_g * np.pi * (device.float_body.tan_alpha * eq.draught) ** 2
    return rigid_heave_natural_period(ds, mass, c33)


# --- Froude-scaled databases ------------------------------------------------------------

#: Version of the Froude scaling of a database (enters the scaled database's content hash).
SCALING_CODE_VERSION = "bagwec-froude-1"


def froude_scale_database(ds, eq, *, length_ratio: float, density_ratio: float):
    """The Froude-scaled copy of a model-scale database (paper convention in and out).

    With S the length ratio, r the density ratio (prototype / model) and g unchanged, in
    dimensionless form A / (rho L^3), B / (rho L^3 omega) and X / (rho g L^2) are the same at
    both scales at the same omega sqrt(L / g) (every basis mode is a unit displacement, m):

    ==========================  ==========  ===============================================
    variable                    unit        prototype / model
    ==========================  ==========  ===============================================
    omega                       rad/s       S^-0.5               (time ~ (L/g)^0.5)
    period, wavelength, k       s, m, 1/m   S^0.5, S, S^-1       (k h kept: same k L)
    added_mass, added_mass_inf  kg          r S^3                (rho L^3)
    radiation_damping           kg/s        r S^2.5              (rho L^3 / T = rho g^0.5 L^2.5)
    excitation, FK, diffraction N/m         r S^2                (rho g L^3 / L = rho g L^2)
    bag_node_r, bag_node_z      m           S
    rho, water_depth, g         -           r rho, S h, g
    ==========================  ==========  ===============================================

    Phases are unchanged (the same k x at the scaled points and frequencies).

    Parameters
    ----------
    ds : xarray.Dataset
        The model-scale database (paper convention).
    eq : bagwec.statics.chain.Equilibrium
        The prototype's mean equilibrium (its device and case fill the attributes).
    length_ratio, density_ratio : float
        S and r.

    Returns
    -------
    xarray.Dataset
        The prototype database, paper convention; attrs ``scaled_from`` (the model's
        content hash), ``froude_length_ratio``, ``froude_density_ratio``, a new
        ``content_hash`` (`scaled_content_hash`).
    """
    if ds.attrs.get("time_convention") != PAPER_CONVENTION:
        raise ValueError("froude_scale_database: expects the paper's convention "
                         f"(time_convention = {ds.attrs.get('time_convention')!r})")
    s, r = float(length_ratio), float(density_ratio)
    factors = {"added_mass": r * s**3, "added_mass_inf": r * s**3,
               "radiation_damping": r * s**2.5, "excitation_force": r * s**2,
               "excitation_force_bem": r * s**2,
               "Froude_Krylov_force": r * s**2, "diffraction_force": r * s**2,
               "bag_node_r": s, "bag_node_z": s}
    out = ds.copy(deep=True)
    for name, factor in factors.items():
        if name in out:
            out[name] = out[name] * factor
            out[name].attrs.update(ds[name].attrs)
    coords = {"omega": s**-0.5, "freq": s**-0.5, "period": s**0.5, "wavenumber": 1 / s,
              "wavelength": s, "water_depth": s, "rho": r}
    out = out.assign_coords({name: out[name] * factor for name, factor in coords.items()
                             if name in out.coords})
    for name in coords:
        if name in out.coords:
            out[name].attrs.update(ds[name].attrs)
    for key in [k for k in out.attrs if k.startswith(("device_", "case_", "equilibrium_"))]:
        del out.attrs[key]
    out.attrs.update(_equilibrium_inputs(eq))
    model_key = str(ds.attrs.get("content_hash", ""))
    out.attrs.update(
        scaled_from=model_key,
        scaled_from_path=str(ds.attrs.get("database_path", "")),
        froude_length_ratio=s, froude_density_ratio=r,
        scaling_code_version=SCALING_CODE_VERSION,
        content_hash=scaled_content_hash(model_key, s, r),
    )
    if "mesh_panel_size" in out.attrs:
        out.attrs["mesh_panel_size"] = float(out.attrs["mesh_panel_size"]) * s
    return out


def scaled_content_hash(model_key: str, length_ratio: float, density_ratio: float) -> str:
    """SHA-256 of a scaled database: the model's content hash, S, r, the scaling version."""
    payload = {"scaled_from": model_key, "length_ratio": float(length_ratio).hex(),
               "density_ratio": float(density_ratio).hex(), "code": SCALING_CODE_VERSION}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def scaled_database(model_ds, eq, *, length_ratio: float, density_ratio: float,
                    cache_dir=None):
    """The Froude-scaled database of a prototype, from the cache or scaled now and cached.

    The file is ``<cache_dir>/hydro_<case>_scaled_<hash12>.nc`` (``cache_dir`` default
    ``bagwec.config.paths.cache_dir("hydro")``), reused when its content hash
    (`scaled_content_hash`) matches; a corrupt one is moved aside and rewritten.

    Returns
    -------
    xarray.Dataset
        Paper convention; ``attrs['database_origin']`` "scaled", ``attrs['database_path']``
        the cached file, ``attrs['scaled_from_path']`` the model's database.
    """
    key = scaled_content_hash(str(model_ds.attrs.get("content_hash", "")), length_ratio,
                              density_ratio)
    name = getattr(getattr(eq, "case", None), "name", "device")
    folder = paths.cache_dir("hydro") if cache_dir is None else Path(cache_dir)
    path = folder / f"hydro_{name}_scaled_{key[:12]}.nc"
    cached = _cached_database(path, key, "scaled")
    if cached is not None:
        return cached
    out = froude_scale_database(model_ds, eq, length_ratio=length_ratio,
                                density_ratio=density_ratio)
    paths.writable_cache_dir(folder)
    stored = to_capytaine_convention(out)
    for k in ("database_path", "from_cache", "database_origin"):
        stored.attrs.pop(k, None)
    save_database(stored, path)
    out.attrs.update(database_path=str(path), from_cache=0, database_origin="scaled")
    return out


def froude_bem_options(length_ratio: float) -> dict:
    """BEM options of a direct solve of a Froude-scaled device (S = ``length_ratio``).

    The defaults of `load_or_compute` are the tank model's: frequencies 0.3-14 rad/s
    (`default_omegas`) and panels of `bagwec.hydro.mesh.DEFAULT_PANEL_SIZE` = 0.04 m. The
    prototype's equivalents are ``omegas`` = default_omegas() / S^0.5 and ``panel_size`` x S
    (the same mesh, scaled, and the same k h), so a direct prototype BEM solves the model's
    discrete problem at full scale.
    """
    s = float(length_ratio)
    return {"omegas": default_omegas() / s**0.5, "panel_size": bmesh.DEFAULT_PANEL_SIZE * s}
