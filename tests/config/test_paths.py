"""config.paths: the one rule for the cache folders, used by the BEM and the C codegen."""

from __future__ import annotations

from pathlib import Path

import pytest

from bagwec.config.paths import CACHE_KINDS, cache_dir


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    assert [cache_dir(kind) for kind in CACHE_KINDS] == [tmp_path / "hydro",
                                                         tmp_path / "codegen"]
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for unset in (True, False):  # unset, or set but empty: the home default
        if unset:
            monkeypatch.delenv("BAGWEC_CACHE_DIR")
        else:
            monkeypatch.setenv("BAGWEC_CACHE_DIR", "")
        assert cache_dir("hydro") == tmp_path / "home" / ".cache" / "bagwec" / "hydro"


def test_cache_dir_rejects_an_unknown_kind():
    with pytest.raises(ValueError, match=r"kind = 'fmu': must be one of hydro, codegen"):
        cache_dir("fmu")


def test_the_bem_cache_is_under_it(monkeypatch, tmp_path, reference_device):
    from bagwec.hydro import bem
    from bagwec.statics.chain import deflated_equilibrium

    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    path = bem.cache_path(deflated_equilibrium(reference_device))
    assert path.parent == tmp_path / "hydro"
    assert Path(path.name).suffix == ".nc"
