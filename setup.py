"""Build hook: ship the FMU wrapper sources of the top-level ``fmu/`` folder in the wheel.

Everything else is in pyproject.toml. The build copies ``fmu/*.c``, ``*.h`` and README.md into
``bagwec/_fmu`` of the build tree (a plain copy, no symlink), where `bagwec.fmu.fmu_source_dir`
finds them in an installed wheel; a source checkout uses ``fmu/`` directly.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

FMU_PATTERNS = ("*.c", "*.h", "README.md")


class BuildPyWithFmu(build_py):
    """build_py plus a copy of the FMU wrapper sources into the package."""

    def run(self):
        super().run()
        source = Path(__file__).resolve().parent / "fmu"
        target = Path(self.build_lib) / "bagwec" / "_fmu"
        target.mkdir(parents=True, exist_ok=True)
        for pattern in FMU_PATTERNS:
            for path in sorted(source.glob(pattern)):
                shutil.copyfile(path, target / path.name)


setup(cmdclass={"build_py": BuildPyWithFmu})
