"""Linear hydrodynamics of the nonlinear model (`bagwec.timedomain.model`) on the basis modes.

A_inf and a radiation memory state space (x' = a x + b qd_basis, memory force c x) on the
2N basis modes of `docs/architecture.md`, from a BEM database and its fit
(`bagwec.timedomain.radiation`), or crude stand-ins for tests without BEM; the excitation
table on the basis modes (`bagwec.timedomain.excitation`); the exact A(w), B(w) of a memory
model; the scaled realisation the model integrates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bagwec.statics.chain import Equilibrium, basis_mode_names
from bagwec.timedomain.excitation import ExcitationTable, strip_excitation, synthetic_excitation
from bagwec.timedomain.radiation import StateSpace, fit_database

__all__ = ["Hydrodynamics", "radiation_matrices"]


@dataclass(frozen=True)
class Hydrodynamics:
    """Linear hydrodynamics on the 2N BEM basis modes.

    Attributes
    ----------
    added_mass_inf : ndarray, shape (2N, 2N)
        A_inf on the basis modes [kg] (use the A_inf the radiation fit was made with).
    radiation : radiation.StateSpace or None
        Memory model (a fitted `RadiationStateSpace` or a synthetic `StateSpace`) on the basis
        modes listed in ``radiation_dofs`` (None: no memory).
    radiation_dofs : tuple of str
        Basis-mode names of the state space inputs/outputs.
    source : str
        Where the coefficients come from (for the run's metadata).
    excitation : ExcitationTable or None
        X(w) on the basis modes (`bagwec.timedomain.excitation`); None: no wave forcing.
    """

    added_mass_inf: np.ndarray
    radiation: StateSpace | None = None
    radiation_dofs: tuple = ()
    source: str = ""
    excitation: ExcitationTable | None = None

    @classmethod
    def from_database(cls, ds, fit=None, **fit_kwargs) -> Hydrodynamics:
        """From a BEM database (paper convention) and its radiation fit (computed if None)."""
        if fit is None:
            fit = fit_database(ds, **fit_kwargs)
        ss = fit.state_space
        names = [str(v) for v in ds["radiating_dof"].values]
        a_inf = ds["added_mass_inf"].sel(influenced_dof=names, radiating_dof=names).values
        a_inf = np.array(a_inf, dtype=float)
        dofs = tuple(ss.dofs)
        idx = [names.index(d) for d in dofs]
        a_inf[np.ix_(idx, idx)] = ss.added_mass_inf  # the A_inf the kernel was fitted with
        a_inf = 0.5 * (a_inf + a_inf.T)
        return cls(added_mass_inf=a_inf, radiation=ss, radiation_dofs=dofs,
                   source=str(ds.attrs.get("database_path", "database")),
                   excitation=ExcitationTable.from_database(ds))

    @classmethod
    def strip_estimate(cls, eq: Equilibrium) -> Hydrodynamics:
        """A crude diagonal added mass without memory, for tests that need no BEM.

        Float 0.6 rho (2/3) pi R_w^3 (a hemisphere at the waterplane), cylinder
        rho (4/3) pi r_c^3 / 2, bag node directions rho 2 pi R_n h (h/2) (a water layer of
        half an element on each node's share of the surface). Not a physical model.
        """
        dev = eq.device
        n = eq.n_elements
        rho, h = dev.water.rho, dev.bag.element_length
        rw = eq.waterplane_radius
        diag = np.zeros(2 * n)
        diag[0] = 0.6 * rho * 2.0 / 3.0 * math.pi * rw**3
        diag[1] = rho * 2.0 / 3.0 * math.pi * dev.cylinder.radius**3
        node_mass = rho * 2 * math.pi * np.asarray(eq.nodes_r[1:n]) * h * h / 2
        diag[2:n + 1] = node_mass
        diag[n + 1:] = node_mass
        return cls(added_mass_inf=np.diag(diag), source="strip estimate (no BEM)",
                   excitation=strip_excitation(eq))

    @classmethod
    def synthetic(cls, eq: Equilibrium, *, seed: int = 0, n_components: int = 4,
                  periods=(2.0, 1.0, 0.6)) -> Hydrodynamics:
        """`strip_estimate` plus a synthetic passive memory model (tests, benchmarks).

        Sections s / (s^2 + w_k s + w_k^2) at the given periods, each with ``n_components``
        rank-one gains lambda v v^T (v random, weighted by sqrt(diag A_inf), unit norm,
        lambda = w_k^2 max(A_inf) / 2), so B(w) peaks near w_k at about the largest added
        mass times w_k.
        Its A(w), B(w) are exact (`frequency_coefficients`): a check of the time
        integration without any fit error. Not a physical model.
        """
        base = cls.strip_estimate(eq)
        a_inf = base.added_mass_inf
        n_b = a_inf.shape[0]
        rng = np.random.default_rng(seed)
        weight = np.sqrt(np.diag(a_inf))
        omegas_k = 2 * np.pi / np.asarray(periods, dtype=float)
        alpha, beta = omegas_k.copy(), omegas_k**2
        gains = []
        for k, w_k in enumerate(omegas_k):
            for _ in range(n_components):
                v = weight * rng.standard_normal(n_b)
                gains.append((k, 0.5 * w_k**2 * np.max(weight) ** 2, v / np.linalg.norm(v)))
        n_x = 2 * len(gains)
        a = np.zeros((n_x, n_x))
        b = np.zeros((n_x, n_b))
        c = np.zeros((n_b, n_x))
        for j, (k, lam, v) in enumerate(gains):
            i = 2 * j
            a[i, i + 1] = 1.0
            a[i + 1, i], a[i + 1, i + 1] = -beta[k], -alpha[k]
            b[i + 1] = math.sqrt(lam) * v
            c[:, i + 1] = math.sqrt(lam) * v
        names = tuple(basis_mode_names(eq.n_elements))
        ss = StateSpace(a=a, b=b, c=c, added_mass_inf=a_inf, dofs=names)
        return cls(added_mass_inf=a_inf, radiation=ss, radiation_dofs=names,
                   source=f"synthetic (strip A_inf, {n_x} memory states, seed {seed})",
                   excitation=synthetic_excitation(eq))

    def frequency_coefficients(self, omegas) -> tuple[np.ndarray, np.ndarray]:
        """A(w), B(w) on the basis modes implied by A_inf and the memory model.

        K(iw) = C (iw - A_r)^-1 B = B(w) + i w (A(w) - A_inf), so A = A_inf + Im K / w,
        B = Re K.

        Returns
        -------
        added_mass, damping : ndarray, shape (n_w, 2N, 2N)
            [kg], [kg/s]
        """
        w = np.atleast_1d(np.asarray(omegas, dtype=float))
        n_b = self.added_mass_inf.shape[0]
        k = np.zeros((w.size, n_b, n_b), dtype=complex)
        if self.radiation is not None and self.radiation.n_states:
            names = list(basis_mode_names(n_b // 2))
            idx = [names.index(d) for d in self.radiation_dofs]
            k[np.ix_(range(w.size), idx, idx)] = self.radiation.realised_transfer(w)
        return self.added_mass_inf[None] + k.imag / w[:, None, None], k.real


def radiation_matrices(hydro: Hydrodynamics, names, t0, omega_ref: float = 4.0):
    """Scaled state space: x_r' = A_r x_r + B_q qd, memory force on the basis = C_b x_r.

    Returns (A_r, B_q, C_b) with B_q = D^-1 B T0 (n_r, n_q) and C_b = C D (2N, n_r) for the
    states scaled x = D x_s. D_j = |row j of (i w_ref - A)^-1 B T0| / w_ref: a scaled state
    has the size of a displacement amplitude [m] of the motion at w_ref that drives it.
    """
    ss = hydro.radiation
    n_b, n_q = t0.shape
    if ss is None or ss.n_states == 0:
        return np.zeros((0, 0)), np.zeros((0, n_q)), np.zeros((n_b, 0))
    idx = [names.index(d) for d in hydro.radiation_dofs]
    a = np.array(ss.a, dtype=float)
    b_q = np.array(ss.b, dtype=float) @ t0[idx]
    c_b = np.zeros((n_b, a.shape[0]))
    c_b[idx] = np.array(ss.c, dtype=float)
    gain = np.linalg.solve(1j * omega_ref * np.eye(a.shape[0]) - a, b_q)
    scale = np.linalg.norm(gain, axis=1) / omega_ref
    scale = np.where(scale > 0, scale, 1.0)
    d, d_inv = np.diag(scale), np.diag(1.0 / scale)
    return d_inv @ a @ d, d_inv @ b_q, c_b @ d
