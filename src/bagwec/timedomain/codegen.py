"""C code of the nonlinear model for CVODES, compiled once and cached (`bagwec.timedomain.model`).

`compiled_dae` generates C (CasADi `CodeGenerator`) for the DAE function with CasADi's
integrator signature (t, x, z, p, u) -> (ode, alg, quad, zero) and its Jacobian, builds a
shared library with the system C compiler (gcc -O1: -O2 builds much slower for little
gain) and loads it with `casadi.external`. Only the block
d(ode)/dx that CVODES's Newton iterations use is computed; the other Jacobian blocks are
declared structurally zero (no forward sensitivities are run with these functions).
`compiled_function` does the same for a function without derivatives (the mapped outputs).

The libraries are cached under ``bagwec.config.paths.cache_dir("codegen")``
(``$BAGWEC_CACHE_DIR/codegen``, default ``~/.cache/bagwec/codegen``), named by the SHA-256
of the generated C of the function, the CasADi version and the flags: the same model reuses
its library across processes.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from bagwec.config import paths

__all__ = ["compiled_dae", "compiled_function"]

FLAGS = ("-O1", "-fPIC", "-shared")


def _compiler() -> str:
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("compiled model: no C compiler (gcc or cc) on the PATH")
    return compiler


def _source(functions, name: str) -> str:
    import casadi as ca

    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for fn in functions:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        return Path(tmp, f"{name}.c").read_text()


def _build(functions, name: str, key_functions=None, cache_dir=None) -> Path:
    """Shared library of ``functions`` from the cache, or generated and compiled."""
    import casadi as ca

    key_source = _source(key_functions or functions, name)
    digest = hashlib.sha256("\n".join([key_source, ca.__version__, *FLAGS]).encode())
    folder = Path(cache_dir) if cache_dir is not None else paths.cache_dir("codegen")
    lib = folder / f"{name}_{digest.hexdigest()[:16]}.so"
    if lib.exists():
        return lib
    paths.writable_cache_dir(folder)  # with $BAGWEC_CACHE_DIR in the message
    source = _source(functions, name) if key_functions is not None else key_source
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        c_file = Path(tmp, f"{name}.c")
        c_file.write_text(source)
        out = Path(tmp, lib.name)
        subprocess.run([_compiler(), *FLAGS, str(c_file), "-o", str(out), "-lm"], check=True,
                       capture_output=True)
        os.replace(out, lib)
    return lib


def compiled_dae(dae: dict, name: str = "bag_dae", cache_dir=None):
    """The DAE of ``dae`` (SX t, x, u, p, ode) as a compiled external CasADi Function.

    Returns
    -------
    casadi.Function
        (t, x, z, p, u) -> (ode, alg, quad, zero), usable as ``casadi.integrator``'s DAE,
        with the Jacobian d(ode)/dx compiled alongside.
    """
    import casadi as ca

    t, x, u, p, ode = dae["t"], dae["x"], dae["u"], dae["p"], dae["ode"]
    z = ca.SX(0, 1)
    empty = ca.SX(0, 1)
    fn = ca.Function(name, [t, x, z, p, u], [ode, empty, empty, empty], ca.dyn_in(),
                     ca.dyn_out())
    full = fn.jacobian()  # names and shapes CasADi expects of jac_<name>
    ins = full.sx_in()
    jac_x = ca.Function("jx", [t, x, p, u], [ca.jacobian(ode, x)])(ins[0], ins[1], ins[3],
                                                                  ins[4])
    outs = []
    for i in range(full.n_out()):
        if full.name_out(i) == "jac_ode_x":
            outs.append(jac_x)
        else:
            outs.append(ca.SX(*full.size_out(i)))
    jac = ca.Function(full.name(), ins, outs, full.name_in(), full.name_out())
    lib = _build([fn, jac], name, key_functions=[fn], cache_dir=cache_dir)
    return ca.external(name, str(lib))


def compiled_function(fn, cache_dir=None):
    """A CasADi Function without derivatives, compiled (cached) and loaded."""
    import casadi as ca

    lib = _build([fn], fn.name(), cache_dir=cache_dir)
    return ca.external(fn.name(), str(lib))
