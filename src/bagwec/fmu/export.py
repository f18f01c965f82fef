"""FMU export of the nonlinear model: CasADi C code + the FMI wrapper of ``fmu/c`` + gcc.

What goes into the archive
--------------------------
- ``sources/bag_model.c/.h``: CasADi code generation of the model's right-hand side
  ``bag_ode``, outputs ``bag_outputs``, validity limits ``bag_limits`` and their forward
  directional derivatives ``bag_ode_fwd``, ``bag_out_fwd`` (SX ``jtimes``: no dense Jacobian
  is generated, which keeps the C small; a prototype's dense SX Jacobian was 3-36 MB of C
  that took gcc -O2 from 77 s to over 7 minutes).
- ``sources/model_data.h``: sizes, default model parameters, the excitation table X(w) of
  the model's excitation components, the map of the 2N basis-mode input forces to them,
  value references (`bagwec.fmu.description.VR`), output selection and offsets.
- ``sources/bagwec_parameters.h``: defaults and limits of the FMU's parameters and inputs
  (`bagwec.fmu.parameters.c_header`, the table the XML is written from).
- The hand-written wrapper from ``bagwec/fmu/c`` (`WRAPPER_FILES`): ``bagwec_model.c/.h``
  (instance data, variables, calls into the CasADi functions, checks, FMU state),
  ``bagwec_step.c/.h`` (the ETD2RK Co-Simulation step), ``bagwec_solver.c/.h`` (its matrix
  functions), ``bagwec_sea.c/.h`` (the JONSWAP sea) and the front-end of the FMI version,
  ``bagwec_fmi2.c`` or ``bagwec_fmi3.c`` (state machine, argument checks). FMI 3.0 adds
  ``sources/buildDescription.xml``.
- ``binaries/linux64/<id>.so`` (FMI 2.0) or ``binaries/x86_64-linux/<id>.so`` (FMI 3.0): gcc
  ``-shared -fPIC -O2 -std=c99 -fvisibility=hidden -lm`` (needs only libc and libm; only the
  fmi2* or fmi3* functions are exported), FMI headers from fmpy's installed package; with
  ``platforms`` including "win64" also ``binaries/win64/<id>.dll`` (``x86_64-windows``),
  cross-compiled with mingw-w64 (`PLATFORMS`).
- ``modelDescription.xml`` (`bagwec.fmu.description`), ``documentation/README.md``.

Co-Simulation integrates with ETD2RK (Cox & Matthews 2002), an exponential integrator of
order 2 built on L, the Jacobian of the right-hand side at the static equilibrium (zero
input) with the current PTO conductance; with phi_1(z) = (e^z - 1)/z, phi_2(z) =
(e^z - 1 - z)/z^2 and N = f - L x:

    a = x + h phi_1(hL) f(t, x),
    x(t + h) = a + h phi_2(hL) (N(t + h, a) - N(t, x)).

The stiff, lightly damped linear dynamics (bag modes up to ~830 rad/s) are integrated
exactly; the error comes from the forcing's variation over a step and the nonlinearity.
e^{hL}, phi_1, phi_2 are computed in C (Taylor series and doubling) once per step size and
whenever pto_control moves the conductance by more than max(linearised, nominal) value.

Model Exchange leaves the integration to the importer; the validity limits are event
indicators there (FMI 3.0: the variables limit_<name>) and fmi*CompletedIntegratorStep checks
them.

The sea inside the FMU
----------------------
wave_mode 0: the regular wave enters through the model's parameters exactly as in
`bagwec.timedomain.integrate` (X(w) interpolated linearly in the table). wave_mode 1: the
JONSWAP sea `fmu_sea` (SplitMix64 phases, the same realisation as
`bagwec.timedomain.waves.jonswap_wave` for the same seed), its excitation with exact first
and second derivatives on the knots t_n = n wave_dt (a Bluestein transform in blocks, exact
phases) and the quintic Hermite input in between that
`bagwec.timedomain.integrate.irregular_input` builds with hold * dt = wave_dt.
wave_mode 2: only the external inputs (added to the waves in the other modes).
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import tempfile
import time
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bagwec.fmu.description import (
    DEFAULT_MODEL_IDENTIFIER,
    OUTPUTS,
    VR,
    build_description_fmi3,
    fmu_variables,
    model_description,
    model_description_fmi3,
    model_identifier_for,
)
from bagwec.fmu.parameters import EXCITATION_INPUT, c_header
from bagwec.statics.chain import length_ratio
from bagwec.timedomain.model import LIMIT_NAMES, OUTPUT_NAMES, PARAMETER_NAMES, BagModel

__all__ = ["ExportResult", "fmu_source_dir", "fmi_header_dir", "fmu_sea", "hydro_provenance",
           "generate_sources", "compile_binary", "compile_binaries", "export_fmu",
           "WRAPPER_FILES", "PLATFORMS", "Platform", "platform_compiler",
           "DEFAULT_MODEL_IDENTIFIER", "model_identifier_for"]

#: The hand-written C files of ``fmu/c`` common to both FMI versions: the model, the
#: Co-Simulation step and its matrix functions, the sea.
WRAPPER_COMMON = ("bagwec_model.c", "bagwec_model.h", "bagwec_step.c", "bagwec_step.h",
                  "bagwec_solver.c", "bagwec_solver.h", "bagwec_sea.c", "bagwec_sea.h")
#: The wrapper files copied into ``sources/`` per FMI version: the common ones and the
#: version's front-end.
WRAPPER_FILES = {2: (*WRAPPER_COMMON, "bagwec_fmi2.c"), 3: (*WRAPPER_COMMON, "bagwec_fmi3.c")}
#: Platform folder of the (default) linux64 binary per FMI version.
PLATFORM_DIR = {2: "linux64", 3: "x86_64-linux"}


@dataclass(frozen=True)
class Platform:
    """A platform an FMU can carry a binary for (`export_fmu` ``platforms``)."""

    name: str            # the FMI 2.0 name, used on the command line
    folder: dict         # {FMI version: folder under binaries/}
    suffix: str          # of the shared library
    compiler: str | None  # executable on the PATH (None: the native gcc or cc)
    package: str | None  # Debian package of the compiler
    flags: tuple         # compiler flags besides -shared, the optimisation and -std=c99


#: linux64 (native gcc) and win64 (cross-compiled with Debian's mingw-w64: -static-libgcc, so
#: the DLL needs only KERNEL32.dll and msvcrt.dll).
PLATFORMS = {
    "linux64": Platform("linux64", {2: "linux64", 3: "x86_64-linux"}, ".so", None, None,
                        ("-fPIC", "-fvisibility=hidden")),
    "win64": Platform("win64", {2: "win64", 3: "x86_64-windows"}, ".dll",
                      "x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64", ("-static-libgcc",)),
}


def platform_compiler(platform: str) -> str:
    """The compiler of a platform (`PLATFORMS`) on this machine, or RuntimeError naming the
    missing compiler and its Debian package."""
    if platform not in PLATFORMS:
        raise ValueError(f"platform {platform!r}: must be one of {', '.join(PLATFORMS)}")
    spec = PLATFORMS[platform]
    if spec.compiler is None:
        cc = shutil.which("gcc") or shutil.which("cc")
        if cc is None:
            raise RuntimeError("no C compiler (gcc or cc) on the PATH: needed for the "
                               f"{platform} FMU binary")
        return cc
    cc = shutil.which(spec.compiler)
    if cc is None:
        raise RuntimeError(f"the {platform} FMU binary needs the cross-compiler "
                           f"{spec.compiler}, which is not on the PATH: install the Debian "
                           f"package {spec.package} (apt-get install {spec.package}, or "
                           "make platform-deps)")
    return cc
_STATE_TAG = 0xBA6EC002


@dataclass(frozen=True)
class ExportResult:
    """What `export_fmu` built."""

    path: Path
    guid: str
    model_identifier: str
    compile_time_s: float
    generated_c_bytes: int
    fmu_bytes: int
    n_states: int
    platforms: tuple = ("linux64",)


def fmu_source_dir() -> Path:
    """The folder with the hand-written C of the wrapper: ``bagwec/fmu/c`` (package data,
    in a source checkout and in an installed wheel alike)."""
    folder = Path(__file__).resolve().parent / "c"
    if not (folder / "bagwec_fmi2.c").is_file():
        raise FileNotFoundError(f"bagwec FMU wrapper sources not found in {folder}")
    return folder


def fmi_header_dir() -> Path:
    """fmpy's folder holding fmi2Functions.h (the FMI headers are not copied into the repo)."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise FileNotFoundError(f"fmi2Functions.h not found in {folder} (fmpy installation)")
    return folder


def fmu_sea(table, *, hs: float, tp: float, gamma: float, seed: int, duration: float):
    """The JONSWAP realisation the FMU draws in wave_mode 1 (`bagwec.timedomain.waves`).

    `jonswap_wave` with its band clipped to the excitation table ``table`` (an
    `ExcitationTable`: the FMU's table), repeat period `REPEAT_FACTOR` duration, no ramp (the
    ramp is applied to the excitation, as in `bagwec.timedomain.integrate.irregular_input`).
    """
    from bagwec.timedomain.waves import jonswap_wave

    return jonswap_wave(hs=hs, tp=tp, gamma=gamma, duration=duration, seed=seed,
                        omega_range=table.omega_range)


def _c_array(name: str, values, ctype: str = "double") -> str:
    vals = np.asarray(values).ravel()
    if ctype == "double":
        body = ", ".join(repr(float(v)) for v in vals) or "0.0"
    else:
        body = ", ".join(str(int(v)) for v in vals) or "0"
    return f"static const {ctype} {name}[{max(vals.size, 1)}] = {{{body}}};\n"


def _model_functions(model: BagModel):
    import casadi as ca

    dae = model.dae
    t, x, u, p = dae["t"], dae["x"], dae["u"], dae["p"]
    dx, du, dp = (ca.SX.sym(n, m) for n, m in (("dx", model.n_x), ("du", model.n_u),
                                                ("dp", model.n_p)))
    xdot = model.ode(t, x, u, p)
    y = model.outputs(t, x, u, p)
    knowns, seeds = ca.vertcat(x, u, p), ca.vertcat(dx, du, dp)
    args = [t, x, u, p, dx, du, dp]
    names = ["t", "x", "u", "p", "dx", "du", "dp"]
    ode_fwd = ca.Function("bag_ode_fwd", args, [ca.jtimes(xdot, knowns, seeds)], names, ["dode"])
    out_fwd = ca.Function("bag_out_fwd", args, [ca.jtimes(y, knowns, seeds)], names, ["dy"])
    return [model.ode, model.outputs, model.limits, ode_fwd, out_fwd]


def _omega_range(model) -> tuple[float, float]:
    """Frequencies [rad/s] of the model's excitation table (the FMU's period ranges)."""
    omega = model.excitation.omega
    return float(omega.min()), float(omega.max())


#: the outputs whose local error the Co-Simulation step controls, relative to their own
#: amplitude (bagwec_step.c), and the accuracy target of each (error / amplitude, issue 12;
#: fmu/c/README.md): the step's tolerance is a fixed fraction of it
STEP_CONTROLLED_OUTPUTS = ("z_float", "z_bottom", "p1", "p2", "tension")
STEP_OUTPUT_TARGETS = (0.01, 0.01, 0.02, 0.02, 0.02)


def generate_sources(model: BagModel, folder, *, guid: str = "{GUID}",
                     fmi_version: int = 2) -> dict:
    """Write the C sources of the FMU into ``folder``.

    Parameters
    ----------
    model : BagModel
        With its excitation table (`BagModel.excitation`: omega (n_w,) [rad/s], X (n_w,
        n_exc) in the model's excitation components [N/m]), written into model_data.h.
    folder : path
    guid : str
        Written into model_data.h.
    fmi_version : int
        2 or 3: the front-end copied, ``bagwec_fmi2.c`` or ``bagwec_fmi3.c``.

    Returns
    -------
    dict
        ``files`` (names in folder), ``generated_c_bytes``.
    """
    import casadi as ca

    from bagwec.statics.chain import basis_mode_names

    if fmi_version not in WRAPPER_FILES:
        raise ValueError(f"fmi_version = {fmi_version!r}: must be 2 or 3")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if model.excitation is None:
        raise ValueError(f"model of case {model.case.name}: no excitation table (its "
                         "hydrodynamics carry none): the FMU needs one")
    omega_db, x_model = model.excitation.omega, model.excitation.force
    if x_model.shape != (omega_db.size, model.n_exc):
        raise ValueError(f"excitation table shape {x_model.shape}: need (n_w, "
                         f"{model.n_exc}) in the model's components")
    functions = _model_functions(model)
    gen = ca.CodeGenerator("bag_model.c", {"with_header": True})
    for f in functions:
        gen.add(f)
    gen.generate(str(folder) + "/")
    c_bytes = (folder / "bag_model.c").stat().st_size
    src = fmu_source_dir()
    wrapper = WRAPPER_FILES[fmi_version]
    for name in wrapper:
        shutil.copyfile(src / name, folder / name)
    basis = basis_mode_names(model.equilibrium.n_elements)
    p_default = model.parameters()
    fmu_out = [name for name, _, _ in OUTPUTS[1:]]
    out_index = [OUTPUT_NAMES.index(n) for n in fmu_out]
    mean_p = model.equilibrium.pressure
    out_offset = [mean_p if n in ("p1", "p2") else 0.0 for n in fmu_out]
    basis_map = np.vstack([model.basis_jacobian.T, model.tension_basis[None, :]])
    sizes = {k: max(getattr(f, f"sz_{k}")() for f in functions) for k in ("arg", "res", "iw",
                                                                           "w")}
    n_p = len(PARAMETER_NAMES)
    lines = [
        "/* Generated by bagwec.fmu: sizes, defaults and tables of one exported model. */",
        "#ifndef BAGWEC_MODEL_DATA_H", "#define BAGWEC_MODEL_DATA_H",
        f'#define BW_GUID "{guid}"',
        f"#define BW_NX {model.n_x}", f"#define BW_NU {model.n_u}", f"#define BW_NP {model.n_p}",
        f"#define BW_NEXC {model.n_exc}", f"#define BW_NBASIS {len(basis)}",
        f"#define BW_NY {len(OUTPUT_NAMES)}", f"#define BW_NLIM {len(LIMIT_NAMES)}",
        f"#define BW_NW {omega_db.size}", f"#define BW_NOUT_FMU {len(OUTPUTS)}",
        f"#define BW_SZ_ARG {sizes['arg']}", f"#define BW_SZ_RES {sizes['res']}",
        f"#define BW_SZ_IW {max(sizes['iw'], 1)}", f"#define BW_SZ_W {max(sizes['w'], 1)}",
        f"#define BW_IP_PTO {PARAMETER_NAMES.index('pto_conductance')}",
        f"#define BW_IP_RAMP {PARAMETER_NAMES.index('ramp_duration')}",
        f"#define BW_IP_OMEGA {PARAMETER_NAMES.index('wave_omega')}",
        f"#define BW_IP_AMPLITUDE {PARAMETER_NAMES.index('wave_amplitude')}",
        f"#define BW_IP_EXC {n_p}",
        f"#define BW_STATE_TAG {_STATE_TAG}u",
        f"#define BW_VR_TIME {VR['time']}", f"#define BW_VR_PAR0 {VR['par0']}",
        f"#define BW_VR_WAVE_MODE {VR['wave_mode']}", f"#define BW_VR_SEED {VR['seed']}",
        f"#define BW_VR_OUT0 {VR['out0']}", f"#define BW_VR_PTO_CONTROL {VR['pto_control']}",
        f"#define BW_VR_EXC0 {VR['exc0']}", f"#define BW_VR_X0 {VR['x0']}",
        f"#define BW_VR_DX0 {VR['dx0']}", f"#define BW_VR_LIM0 {VR['lim0']}", "",
        _c_array("bw_p_default", p_default), _c_array("bw_x0", model.initial_state()),
        _c_array("bw_omega_db", omega_db.astype(float)),
        _c_array("bw_x_re", x_model.real), _c_array("bw_x_im", x_model.imag),
        _c_array("bw_basis_map", basis_map),
        _c_array("bw_out_index", out_index, "int"), _c_array("bw_out_offset", out_offset),
        f"#define BW_N_ERR_OUT {len(STEP_CONTROLLED_OUTPUTS)}",
        _c_array("bw_err_out_index", [OUTPUT_NAMES.index(n) for n in STEP_CONTROLLED_OUTPUTS],
                 "int"),
        _c_array("bw_err_out_target", STEP_OUTPUT_TARGETS),
        "static const char *const bw_limit_names[BW_NLIM] = {"
        + ", ".join(f'"{n}"' for n in LIMIT_NAMES) + "};",
        "static const char *const bw_basis_names[BW_NBASIS] = {"
        + ", ".join(f'"{EXCITATION_INPUT.name.format(mode=n)}"' for n in basis) + "};",
        "#endif", ""]
    (folder / "model_data.h").write_text("\n".join(lines))
    (folder / "bagwec_parameters.h").write_text(c_header(model.defaults["pto_conductance"],
                                                            _omega_range(model),
                                                            length_scale=length_ratio(
                                                                model.device)))
    files = ["bag_model.c", "bag_model.h", "model_data.h", "bagwec_parameters.h", *wrapper]
    return {"files": files, "generated_c_bytes": c_bytes}


def compile_binaries(folder, root, binaries: dict, compilers: dict, *,
                     optimisation: str = "-O2") -> float:
    """`compile_binary` for every platform at once (one thread each: gcc runs in parallel);
    ``binaries`` maps the archive name of each library (under ``root``) to its platform,
    ``compilers`` a platform to its compiler (`platform_compiler`); wall seconds taken."""
    from concurrent.futures import ThreadPoolExecutor

    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=len(binaries)) as pool:
        jobs = [pool.submit(compile_binary, folder, Path(root) / name,
                            optimisation=optimisation, compiler=compilers[p], platform=p)
                for name, p in binaries.items()]
        for job in jobs:
            job.result()
    return time.perf_counter() - start


def compile_binary(folder, output, *, optimisation: str = "-O2",
                   compiler: str | None = None, platform: str = "linux64") -> float:
    """Compile the C sources of ``folder`` into the shared library ``output``; seconds taken.

    linux64: gcc -shared -fPIC <opt> -std=c99 -fvisibility=hidden -I<fmpy headers> *.c -lm:
    only the functions the FMI header declares (fmi2* or fmi3*, whichever front-end is in
    ``folder``) are exported. win64: x86_64-w64-mingw32-gcc -shared <opt> -std=c99
    -static-libgcc ... -lm (the header marks them __declspec(dllexport)).
    """
    cc = compiler or platform_compiler(platform)
    folder = Path(folder)
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    sources = sorted(str(p) for p in folder.glob("*.c"))
    cmd = [cc, "-shared", optimisation, "-std=c99", *PLATFORMS[platform].flags,
           f"-I{folder}", f"-I{fmi_header_dir()}", *sources, "-o", str(output), "-lm"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"FMU compilation failed ({' '.join(cmd)}):\n{proc.stderr[-4000:]}")
    return elapsed


def hydro_provenance(source: str) -> str:
    """Where the hydrodynamics come from, without a path of the exporting machine.

    ``source`` (`Hydrodynamics.source`) is the database's path for BEM hydrodynamics: it
    becomes ``BEM database <file name> (sha256 <first 16 hex digits of the file>)``; a path
    that no longer exists only its file name; other sources (strip, synthetic) are kept.
    """
    path = Path(source)
    if not (path.is_absolute() or len(path.parts) > 1 or path.suffix == ".nc"):
        return source
    if path.is_file():
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
        return f"BEM database {path.name} (sha256 {digest})"
    return f"BEM database {path.name}"


def _state_descriptions(model: BagModel) -> list[str]:
    n_q = model.n_q
    out = ["float draught deviation [m]"]
    out += [f"element {i} angle deviation times element length [m]" for i in range(1, n_q)]
    out += ["float draught rate [m/s]"]
    out += [f"element {i} angle rate times element length [m/s]" for i in range(1, n_q)]
    out += ["air volume moved from V2 to V1 at the mean density [L]"]
    out += [f"scaled radiation state {i} [1]" for i in range(model.n_r)]
    return out


def export_fmu(model: BagModel, path, *, fmi_version: int = 2,
               model_identifier: str = DEFAULT_MODEL_IDENTIFIER, optimisation: str = "-O2",
               description: str | None = None, platforms=("linux64",)) -> ExportResult:
    """Export the model as one FMU with Model Exchange and Co-Simulation (FMI 2.0 or 3.0).

    Parameters
    ----------
    model : BagModel
        With its excitation table (see `generate_sources`).
    path : path
        The .fmu file written.
    fmi_version : int
        2 or 3 (the same model and variables behind the front-end of the version; FMI 3.0
        adds ``time`` as the independent variable, ``binaries/x86_64-linux``).
    model_identifier : str
        C identifier: the binary's name (`model_identifier_for` a case).
    optimisation : str
        gcc optimisation flag.
    platforms : sequence of str
        Binaries to build (`PLATFORMS`): "linux64" (gcc) and/or "win64" (cross-compiled
        with mingw-w64), in binaries/linux64, binaries/win64 (FMI 3.0: x86_64-linux,
        x86_64-windows); compiled side by side. ``sources/`` builds on any other platform.

    Returns
    -------
    ExportResult
    """

    from bagwec import __version__
    from bagwec.statics.chain import basis_mode_names

    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}: must be 2 or 3")
    if not model_identifier.isidentifier():
        raise ValueError(f"model_identifier = {model_identifier!r}: must be a C identifier")
    platforms = tuple(dict.fromkeys(platforms))
    if not platforms:
        raise ValueError("platforms: at least one (linux64, win64)")
    compilers = {p: platform_compiler(p) for p in platforms}  # before any work
    path = Path(path)
    basis = basis_mode_names(model.equilibrium.n_elements)
    variables = fmu_variables(basis, model.n_x, model.defaults["pto_conductance"],
                              _state_descriptions(model), omega_range=_omega_range(model),
                              length_scale=length_ratio(model.device))
    desc = description or (f"bagwec air-bag WEC, case {model.case.name}: {model.n_x} states "
                           f"({model.n_r} radiation), hydrodynamics: "
                           f"{hydro_provenance(model.hydro.source)}")
    with tempfile.TemporaryDirectory(prefix="bagwec_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "sources"
        info = generate_sources(model, src, fmi_version=fmi_version)
        digest = hashlib.sha256()
        for name in info["files"]:
            digest.update((src / name).read_bytes())
        guid = "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"
        data = (src / "model_data.h").read_text().replace('"{GUID}"', f'"{guid}"')
        (src / "model_data.h").write_text(data)
        c_files = [f for f in info["files"] if f.endswith(".c")]
        if fmi_version == 2:
            xml = model_description(variables, model_identifier=model_identifier, guid=guid,
                                    description=desc, n_event_indicators=len(LIMIT_NAMES),
                                    source_files=c_files, version=__version__)
        else:
            xml = model_description_fmi3(variables, model_identifier=model_identifier,
                                         token=guid, description=desc, version=__version__,
                                         limit_names=LIMIT_NAMES)
            (src / "buildDescription.xml").write_text(
                build_description_fmi3(model_identifier, c_files))
            info["files"].append("buildDescription.xml")
        (tmp / "modelDescription.xml").write_text(xml)
        binaries = {}
        for p in platforms:
            spec = PLATFORMS[p]
            binaries[f"binaries/{spec.folder[fmi_version]}/{model_identifier}{spec.suffix}"] = p
        seconds = compile_binaries(src, tmp, binaries, compilers, optimisation=optimisation)
        readme = fmu_source_dir() / "README.md"
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(tmp / "modelDescription.xml", "modelDescription.xml")
            for name in binaries:
                zf.write(tmp / name, name)
            for name in info["files"]:
                zf.write(src / name, f"sources/{name}")
            if readme.is_file():
                zf.write(readme, "documentation/README.md")
    return ExportResult(path=path, guid=guid, model_identifier=model_identifier,
                        compile_time_s=seconds, generated_c_bytes=info["generated_c_bytes"],
                        fmu_bytes=path.stat().st_size, n_states=model.n_x,
                        platforms=platforms)
