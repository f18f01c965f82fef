"""The wave excitation table of a time-domain model: X(w) per unit wave amplitude.

One table travels with the model it belongs to (`bagwec.timedomain.model.BagModel.excitation`)
instead of an ``(omega, X)`` tuple beside it. Between its frequencies the table is
interpolated linearly in the real and imaginary parts (`ExcitationTable.at`), by the
time-domain runs, the FMU (the same rule in C) and the validation reference alike, so the
three see the same force.

Tables on the 2N BEM basis modes come from a database (`from_database`), from the strip
estimate (`strip_excitation`: Froude-Krylov heave force of the float's waterplane only) or
are made up for builds without BEM (`synthetic_excitation`); `ExcitationTable.mapped`
carries a basis table to a model's coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bagwec.statics.chain import basis_mode_names

__all__ = ["ExcitationTable", "strip_excitation", "synthetic_excitation"]


@dataclass(frozen=True)
class ExcitationTable:
    """Excitation per unit incident amplitude on named components, e^{+i w t} convention.

    Attributes
    ----------
    omega : ndarray, shape (n_w,)
        Frequencies, strictly increasing [rad/s].
    force : ndarray, complex, shape (n_w, n_components)
        X(w) per unit wave amplitude [N/m] (generalized forces: [N m/m] for angles).
    components : tuple of str
        Name of each column (basis modes, or the model's coordinates and ``top_tension``).
    source : str
        Where the values come from (a database path, "strip estimate", "synthetic").
    """

    omega: np.ndarray = field(repr=False)
    force: np.ndarray = field(repr=False)
    components: tuple
    source: str = ""

    def __post_init__(self):
        omega = np.asarray(self.omega, dtype=float)
        force = np.asarray(self.force, dtype=complex)
        if omega.ndim != 1 or omega.size < 2:
            raise ValueError(f"excitation omega shape {omega.shape}: must be 1-D with >= 2 "
                             "frequencies")
        if not np.all(np.isfinite(omega)) or np.any(np.diff(omega) <= 0) or omega[0] <= 0:
            raise ValueError(f"excitation omega {omega[0]:.4g}..{omega[-1]:.4g} rad/s: must "
                             "be finite, > 0 and strictly increasing")
        if force.shape != (omega.size, len(self.components)):
            raise ValueError(f"excitation force shape {force.shape}: must be "
                             f"({omega.size}, {len(self.components)}) (omega, components)")
        if not np.all(np.isfinite(force)):
            bad = int(np.argwhere(~np.isfinite(force))[0][0])
            raise ValueError(f"excitation force ({self.source or 'table'}): non-finite value "
                             f"at omega = {omega[bad]:.4g} rad/s")
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "force", force)
        object.__setattr__(self, "components", tuple(str(c) for c in self.components))

    @property
    def omega_range(self) -> tuple[float, float]:
        """Lowest and highest frequency of the table [rad/s]."""
        return float(self.omega[0]), float(self.omega[-1])

    def at(self, omega) -> np.ndarray:
        """X at ``omega`` [rad/s], linear in the real and imaginary parts; shape (n, n_comp).

        Raises
        ------
        ValueError
            If a frequency lies outside the table (no extrapolation).
        """
        from bagwec.timedomain.waves import interpolate_excitation

        return interpolate_excitation(self.omega, self.force, omega)

    def mapped(self, matrix, components, source: str | None = None) -> ExcitationTable:
        """The table in other coordinates, X_new = X @ matrix (matrix: (n_comp, n_new))."""
        matrix = np.asarray(matrix)
        if matrix.shape[0] != self.force.shape[1] or matrix.shape[1] != len(components):
            raise ValueError(f"mapping matrix shape {matrix.shape}: must be "
                             f"({self.force.shape[1]}, {len(components)})")
        return ExcitationTable(omega=self.omega, force=self.force @ matrix,
                               components=tuple(components),
                               source=self.source if source is None else source)

    @classmethod
    def from_database(cls, ds) -> ExcitationTable:
        """The basis-mode excitation of a BEM database (paper convention, direction 0)."""
        convention = ds.attrs.get("time_convention", "")
        if "+i" not in convention:
            raise ValueError(f"database time_convention = {convention!r}: must be the paper's "
                             "exp(+i omega t) (use bagwec.hydro.bem.load_database)")
        names = [str(v) for v in ds["influenced_dof"].values]
        x = ds["excitation_force"]
        if "wave_direction" in x.dims:
            x = x.isel(wave_direction=0)
        x = x.sel(influenced_dof=names).transpose("omega", "influenced_dof").values
        return cls(omega=ds["omega"].values, force=x, components=tuple(names),
                   source=str(ds.attrs.get("database_path", "database")))


def _waterplane_force(eq) -> float:
    """rho g pi R_w^2: the hydrostatic heave force of a unit rise of the waterline [N/m]."""
    water = eq.device.water
    return water.rho * water.g * math.pi * eq.waterplane_radius**2


def strip_excitation(eq, omegas=None) -> ExcitationTable:
    """Froude-Krylov heave force of the waterplane only, rho g pi R_w^2 e^{-k d/2} (no BEM).

    k from the finite-depth dispersion relation; the other basis modes get no force. A crude
    stand-in for development runs without a BEM database, not a physical model.
    """
    from bagwec.hydro.dispersion import wave_number

    water = eq.device.water
    w = np.linspace(0.3, 14.0, 140) if omegas is None else np.asarray(omegas, dtype=float)
    k = wave_number(w, water.depth, water.g)
    names = basis_mode_names(eq.n_elements)
    x = np.zeros((w.size, len(names)), dtype=complex)
    x[:, 0] = _waterplane_force(eq) * np.exp(-k * eq.draught / 2)
    return ExcitationTable(omega=w, force=x, components=tuple(names), source="strip estimate")


def synthetic_excitation(eq, omegas=None) -> ExcitationTable:
    """A smooth made-up basis-mode X(w) for builds without BEM (tests, quick exports).

    Float heave: rho g pi R_w^2 e^{-k d/2} e^{-0.1 i w} (Froude-Krylov-like, d the draught);
    each bag/cylinder basis mode: 0.02 rho g pi R_w^2 e^{k min(z_j, 0)} (z_j its node),
    k = w^2/g (deep water). Not physical.
    """
    water = eq.device.water
    w = np.linspace(0.3, 14.0, 138) if omegas is None else np.asarray(omegas, dtype=float)
    k = w**2 / water.g
    force = _waterplane_force(eq)
    n = eq.n_elements
    names = basis_mode_names(n)
    x = np.zeros((w.size, 2 * n), dtype=complex)
    x[:, 0] = force * np.exp(-k * eq.draught / 2) * np.exp(-0.1j * w)
    depth = np.concatenate([[eq.nodes_z[-1]], eq.nodes_z[1:n], eq.nodes_z[1:n]])
    x[:, 1:] = 0.02 * force * np.exp(k[:, None] * np.minimum(depth, 0.0)[None, :])
    return ExcitationTable(omega=w, force=x, components=tuple(names), source="synthetic")
