"""No path of the exporting machine in an FMU: the modelDescription.xml `description` named
the BEM database by its absolute path; it now gives its file name and content hash."""

import hashlib
import re
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

from tests.conftest import REPO, reference_path, scenario_path

pytestmark = pytest.mark.integration


def _machine_paths(*extra):
    """Absolute paths of this machine an export could leak (the longest first)."""
    import fmpy

    candidates = {str(REPO), str(Path.home()), tempfile.gettempdir(), sys.prefix,
                  str(Path(fmpy.__file__).parent), *map(str, extra)}
    return sorted((p for p in candidates if len(p) > 1), key=len, reverse=True)


def test_bem_fmu_carries_no_machine_path(tmp_path):
    """Before: description="... hydrodynamics: /work/.../bagwec/hydro/data/hydro_U.nc"."""
    pytest.importorskip("fmpy")
    from bagwec.workflow.case import assemble
    from bagwec.workflow.export import export_case

    database = reference_path("U")
    case = assemble(scenario_path("U"), hydro="bem", database=database)
    out = tmp_path / "build" / "case_U.fmu"
    export_case(case, out, optimisation="-O0")
    leaks = _machine_paths(database.parent, tmp_path)
    with zipfile.ZipFile(out) as zf:
        texts = {name: zf.read(name).decode("utf-8", "replace") for name in zf.namelist()
                 if name == "modelDescription.xml" or name.startswith(("sources/",
                                                                        "documentation/"))}
    assert any(n.startswith("sources/") for n in texts)
    for name, text in texts.items():
        for path in leaks:
            assert path not in text, f"{name} contains {path}"
        # nor any other absolute POSIX or Windows path
        assert not re.search(r"(?<![\w.:/])/(home|tmp|work|root|usr|opt|var|mnt)/", text), name
        assert not re.search(r"\b[A-Za-z]:\\\\", text), name
    digest = hashlib.sha256(database.read_bytes()).hexdigest()[:16]
    assert f"BEM database {database.name} (sha256 {digest})" in texts["modelDescription.xml"]


def test_hydro_provenance():
    from bagwec.fmu.export import hydro_provenance

    assert hydro_provenance("strip estimate (no BEM)") == "strip estimate (no BEM)"
    assert hydro_provenance("/nowhere/cache/hydro_X.nc") == "BEM database hydro_X.nc"
