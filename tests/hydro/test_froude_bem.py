"""A direct prototype BEM against the Froude-scaled model database (`bagwec.hydro.bem`)."""

from __future__ import annotations

import numpy as np
import pytest

import bagwec
from bagwec.hydro import bem
from tests.conftest import SCENARIOS


@pytest.mark.slow
def test_direct_prototype_bem_agrees_with_the_froude_scaled_database(tmp_path, monkeypatch):
    """Capytaine on the scaled mesh at 3 frequencies vs the scaled database: 1 % per entry.

    Entries of interest: every A_ij, B_ij, X_i whose size (max over the three frequencies)
    is at least 1e-3 of the largest of its variable, each normalised by its own size.
    """
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    proto = bagwec.assemble(SCENARIOS / "prototype_M.toml")
    scaled = proto.database.dataset
    s = proto.scenario.scale.factor
    options = bem.froude_bem_options(s)
    picks = [4, 20, 36]  # 1.5, 4.8 (near the float's heave peak of B), 9.5 rad/s at model scale
    omegas = options["omegas"][picks]
    direct = bem.haskind_excitation(bem.to_paper_convention(bem.compute_database(
        proto.equilibrium, omegas=omegas, panel_size=options["panel_size"], progress=False)))
    ref = scaled.sel(omega=omegas, method="nearest")
    np.testing.assert_allclose(ref["omega"].values, omegas, rtol=1e-12)
    worst = {}
    for name in ("added_mass", "radiation_damping", "excitation_force"):
        a = np.asarray(direct[name].values)
        b = np.asarray(ref[name].transpose(*direct[name].dims).values)
        axis = direct[name].dims.index("omega")
        size = np.max(np.abs(b), axis=axis, keepdims=True)
        interest = size >= 1e-3 * size.max()
        err = np.abs(a - b) / np.where(interest, size, np.inf)
        worst[name] = float(err.max())
    print("direct vs scaled, worst per-entry error:", worst)
    assert max(worst.values()) < 0.01, worst
    a_inf = direct["added_mass_inf"].values
    b_inf = scaled["added_mass_inf"].values
    size = np.abs(np.diagonal(b_inf))
    assert np.max(np.abs(np.diagonal(a_inf) - np.diagonal(b_inf)) / size) < 0.01
