"""config.paths: the one rule for the cache folders (BEM, C codegen, capytaine's own), and the
checks of the paths a command is told to write (the CLI rows: tests/cli/test_bad_inputs.py)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

from bagwec.config.paths import (
    CACHE_KINDS,
    PathError,
    cache_dir,
    prepare_capytaine_cache,
    writable_cache_dir,
    writable_dir,
    writable_file,
)


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    assert [cache_dir(kind) for kind in CACHE_KINDS] == [tmp_path / "hydro",
                                                         tmp_path / "codegen",
                                                         tmp_path / "capytaine",
                                                         tmp_path / "radiation"]
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for unset in (True, False):  # unset, or set but empty: the home default
        if unset:
            monkeypatch.delenv("BAGWEC_CACHE_DIR")
        else:
            monkeypatch.setenv("BAGWEC_CACHE_DIR", "")
        assert cache_dir("hydro") == tmp_path / "home" / ".cache" / "bagwec" / "hydro"


def test_cache_dir_rejects_an_unknown_kind():
    with pytest.raises(ValueError,
                       match=r"kind = 'fmu': must be one of hydro, codegen, capytaine, radiation"):
        cache_dir("fmu")


def test_the_bem_cache_is_under_it(monkeypatch, tmp_path, reference_device):
    from bagwec.hydro import bem
    from bagwec.statics.chain import deflated_equilibrium

    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path))
    path = bem.cache_path(deflated_equilibrium(reference_device))
    assert path.parent == tmp_path / "hydro"
    assert Path(path.name).suffix == ".nc"


def test_writable_file_and_dir_accept_new_paths(tmp_path):
    assert writable_file(tmp_path / "new" / "deeper" / "x.nc", "--out") == (
        tmp_path / "new" / "deeper" / "x.nc")
    (tmp_path / "old.nc").write_text("")
    assert writable_file(tmp_path / "old.nc", "--out") == tmp_path / "old.nc"
    assert writable_dir(tmp_path / "run" / "a", "--out") == tmp_path / "run" / "a"
    assert writable_dir(tmp_path, "--out") == tmp_path
    assert not (tmp_path / "new").exists() and not (tmp_path / "run").exists()  # no side effect
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.nc"]  # probes removed


def test_writable_file_and_dir_reject_the_wrong_kind(tmp_path):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(PathError, match=r"^--out .*: is a folder; give a file path"):
        writable_file(tmp_path, "--out")
    with pytest.raises(PathError, match=r"^--out .*a_file: is a file, not a folder"):
        writable_dir(tmp_path / "a_file", "--out")
    with pytest.raises(PathError, match=r"a_file is a file, not a folder; give a file path"):
        writable_file(tmp_path / "a_file" / "x.nc", "-o")


def test_writable_cache_dir_names_the_variable(monkeypatch, tmp_path):
    (tmp_path / "a_file").write_text("")
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "a_file"))
    with pytest.raises(PathError, match=r"cache folder .*a_file/hydro is not writable .*set "
                                        r"BAGWEC_CACHE_DIR to a writable folder \(it is "):
        writable_cache_dir(cache_dir("hydro"))
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    assert writable_cache_dir(cache_dir("hydro")).is_dir()


def test_capytaine_cache_goes_under_bagwec_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("CAPYTAINE_CACHE_DIR", raising=False)
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "cache"))
    assert prepare_capytaine_cache() == tmp_path / "cache" / "capytaine"
    assert os.environ["CAPYTAINE_CACHE_DIR"] == str(tmp_path / "cache" / "capytaine")
    # not writable (a file in the way): a temporary folder, so that imports still work
    (tmp_path / "a_file").write_text("")
    monkeypatch.delenv("CAPYTAINE_CACHE_DIR")
    monkeypatch.setenv("BAGWEC_CACHE_DIR", str(tmp_path / "a_file"))
    folder = prepare_capytaine_cache()
    assert folder.parent == Path(tempfile.gettempdir())
    # the user's own choice is kept
    monkeypatch.setenv("CAPYTAINE_CACHE_DIR", str(tmp_path / "mine"))
    assert prepare_capytaine_cache() == tmp_path / "mine"
