"""``bagwec fit SCENARIO [--json] [--plot FILE.png] [--database FILE.nc] [--transform T.npy]
[--method spectral-factor|common-pole]``.

The MIMO radiation state-space fit of the case's BEM database (`bagwec.timedomain.radiation`). The
database is the cached one of the case's mean equilibrium (`bagwec.hydro.bem.load_or_compute`,
computed if missing) unless ``--database`` names one. Without ``--transform`` the kernel is
fitted on the database's own basis modes, after dropping modes whose added-mass diagonal is
negligible; ``--transform T.npy`` (array (n_basis, n_q)) fits it on model coordinates
A_q = T^T A T.

``--method spectral-factor`` fits K = Z + Z^T from a rank-one spectral factor
(`bagwec.timedomain.spectral`): passive and symmetric by construction, every retained entry
within 5 % of its own size. ``--method common-pole`` fits the same data on the same response
rows with common poles and passivity by cutting planes. The default is the scenario's
``[run] radiation_fit`` (spectral-factor unless it says otherwise), the fit `simulate`,
`run` and the FMU of that scenario use. ``--transform`` (model coordinates, no response
rows) is always the common-pole fit; the output names the method.

The report judges every entry K_ij by its own size (the data's causal kernel, Ogilvie A_inf)
and marks it retained (the 5 % goal applies) or left out with the reason: data not causal to
5 % (Kramers-Kronig), or a whole value moving no output by more than 1e-4 of its peak
(`bagwec.timedomain.radiation.EntryJudgement`). JSON per entry: ``max_rel_error``,
``size_kg_s``, ``response_effect``, ``retained``, ``whole_effect``,
``causality_deviation``, ``left_out_because``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bagwec.cli.common import plot_path, print_json
from bagwec.config.paths import writable_file
from bagwec.config.runspec import RADIATION_FITS
from bagwec.timedomain.radiation import ENTRY_TOLERANCE

__all__ = ["register", "fit_summary", "fit_scenario"]

JSON_KEYS = ("order", "n_states", "max_rel_error", "mean_rel_error", "passivity_margin",
             "stable")


def fit_summary(fit, linear=None) -> dict:
    """The JSON of ``bagwec fit``: the report's keys, the fitted modes, the fit judged entry
    by entry (`RadiationFit.entry_errors`) and the modes it dropped with the reason; with
    ``linear`` (the case's `LinearCase`) also the frequency model's outputs with the fitted A
    and B against the BEM's (`bagwec.validation.analysis.fit_response_errors`, 200 periods
    over the band)."""
    out = fit.report.as_dict()
    dofs = list(fit.state_space.dofs)
    out["dofs"] = dofs
    judged = fit.entry_errors()
    size, error, effect = judged["size"], judged["error"], judged["effect"]
    retained, reasons = judged["retained"], judged["reasons"]

    def entry(i, j):
        out = {"influenced_dof": dofs[i], "radiating_dof": dofs[j],
               "size_kg_s": float(size[i, j]),
               "size_relative": float(size[i, j] / size.max()) if size.max() > 0 else 0.0,
               "max_rel_error": float(error[i, j]),
               "response_effect": None if effect is None else float(effect[i, j]),
               "retained": None if retained is None else bool(retained[i, j])}
        if retained is not None:
            out.update(whole_effect=float(judged["judgement"].whole[i, j]),
                       causality_deviation=float(judged["judgement"].causality[i, j]),
                       left_out_because=reasons.get((i, j)))
        return out

    entries = [entry(i, j) for i in range(len(dofs)) for j in range(i, len(dofs))]
    entries.sort(key=lambda e: -e["max_rel_error"])
    out["entry_tolerance"] = ENTRY_TOLERANCE
    out["entries_over_tolerance"] = sum(e["max_rel_error"] > ENTRY_TOLERANCE for e in entries)
    kept = [e for e in entries if e["retained"]]
    out["entries_retained"] = None if retained is None else len(kept)
    out["retained_over_tolerance"] = None if retained is None else sum(
        e["max_rel_error"] > ENTRY_TOLERANCE for e in kept)
    out["entry_errors"] = entries
    out["dropped_modes"] = [{"mode": name, "reason": reason} for name, reason in fit.dropped]
    if linear is not None:
        from bagwec.validation.analysis import fit_response_errors

        lo, hi = fit.report.band
        out["response_errors"] = fit_response_errors(linear, fit, np.linspace(lo, hi, 200))
    return out


def fit_scenario(scenario_path, *, database=None, transform=None, max_rel_error: float = 0.02,
                 max_response_error: float = 1.5e-3, method: str | None = None):
    """The radiation fit of a case's database and the case's linear model.

    Parameters
    ----------
    scenario_path : str or Path
        Case TOML file (`bagwec.workflow.case.assemble` finds its database).
    database : str or Path, optional
        BEM database file to use instead of the case's own.
    transform : array_like, optional
        Jacobian (n_basis, n_q) of the basis modes w.r.t. the model coordinates (then the fit
        is made here in those coordinates, not the case's basis-mode fit).
    max_rel_error : float
        Kernel error target (Frobenius) over periods 0.6-4 s of a fit on the kernel alone
        (``transform``) [-]; reported for the others.
    max_response_error : float
        Target of the response rows the case's fit is made on [-].
    method : {"spectral-factor", "common-pole"}, optional
        The radiation fit: common poles (`bagwec.timedomain.radiation.fit_database`) with
        passivity by cutting planes, or the spectral factor, passive and symmetric by
        construction and judged entry by entry (`bagwec.timedomain.spectral`; not with
        ``transform``). Default: the scenario's ``[run] radiation_fit``; with
        ``transform`` the common-pole fit.

    Returns
    -------
    fit : bagwec.timedomain.radiation.RadiationFit
    linear : bagwec.workflow.case.LinearCase or None
        The frequency model on the basis modes the fit is judged against (`fit_summary`);
        None with ``transform`` (the fit is then on T's coordinates, not the basis modes).
    """
    from bagwec.workflow.case import assemble

    if method is not None and method not in RADIATION_FITS:
        raise ValueError(f"method = {method!r}: must be one of {', '.join(RADIATION_FITS)}")
    if method == "spectral-factor" and transform is not None:
        raise ValueError("method = 'spectral-factor' is fitted on the case's response rows, "
                         "which are on the basis modes: not with a transform")
    case = assemble(scenario_path, hydro="bem", database=database,
                    max_rel_error=max_rel_error, max_response_error=max_response_error,
                    radiation_method=method)
    if transform is None:
        return case.radiation_fit, case.linear
    from bagwec.timedomain.radiation import fit_database

    return fit_database(case.database.dataset, transform=transform,
                        max_rel_error=max_rel_error), None


def _run(args) -> int:
    transform = None
    if args.transform is not None:
        transform = np.load(args.transform)
    if not 0 < args.max_rel_error < 1:
        raise ValueError(f"--max-rel-error = {args.max_rel_error}: must be in (0, 1)")
    if not 0 < args.max_response_error < 1:
        raise ValueError(f"--max-response-error = {args.max_response_error}: must be in "
                         "(0, 1)")
    plot = None if args.plot is None else plot_path(args.plot)
    if plot is not None:
        writable_file(plot, "--plot")  # before a BEM the database may need
    fit, linear = fit_scenario(args.scenario, database=args.database, transform=transform,
                               max_rel_error=args.max_rel_error,
                               max_response_error=args.max_response_error, method=args.method)
    written = None
    if plot is not None:
        from bagwec.plotting.radiation import plot_fit

        written = plot_fit(fit, plot)
    summary = fit_summary(fit, linear)
    method = fit.report.method
    if args.json:
        print_json(summary)
        return 0
    r = fit.report
    print(f"{method} fit, {len(summary['dofs'])} modes: order {r.order}, {r.n_states} states "
          f"(subspace rank {r.subspace_rank}), max rel error {r.max_rel_error:.4f}, mean "
          f"{r.mean_rel_error:.4f} over {r.band[0]:.3f}-{r.band[1]:.3f} rad/s, passivity margin "
          f"{r.passivity_margin:.3g}, stable {r.stable}")
    if r.response_error is not None:
        print(f"fitted on the responses: largest first-order change of an output "
              f"{r.response_error:.3%} of its peak (power rows x 2/3), subspace of "
              f"{r.subspace_rank} kernel modes")
    for d in summary["dropped_modes"]:
        print(f"dropped {d['mode']}: {d['reason']}")
    n_entries = len(summary["entry_errors"])
    print(f"entries of K fitted worse than {ENTRY_TOLERANCE:.0%} of their own size: "
          f"{summary['entries_over_tolerance']} of {n_entries}")
    shown = summary["entry_errors"]
    if summary["entries_retained"] is not None:
        left = [e for e in shown if not e["retained"]]
        kinds = {}
        for e in left:
            kinds.setdefault(e["left_out_because"].split(":")[0], []).append(e)
        print(f"retained (the {ENTRY_TOLERANCE:.0%} goal applies): "
              f"{summary['entries_retained']} of {n_entries}, "
              f"{summary['retained_over_tolerance']} of them worse than "
              f"{ENTRY_TOLERANCE:.0%}; left out: "
              + ", ".join(f"{len(v)} {k}" for k, v in kinds.items()))
        for e in left:
            if not e["left_out_because"].startswith("negligible"):
                print(f"  left out {e['influenced_dof']} / {e['radiating_dof']}: "
                      f"{e['left_out_because']}")
        shown = [e for e in shown if e["retained"]]
    print("worst retained entries:" if summary["entries_retained"] is not None else "worst:")
    for e in shown[:5]:
        print(f"  {e['influenced_dof']} / {e['radiating_dof']}: {e['max_rel_error']:.1%} of "
              f"max |K| = {e['size_kg_s']:.3g} kg/s")
    if "response_errors" in summary:
        errs = ", ".join(f"{k} {v:.2%}" for k, v in summary["response_errors"].items())
        print(f"frequency model with the fitted A and B against the BEM's, relative to each "
              f"output's peak over the band: {errs}")
    if written is not None:
        print(f"figure: {written}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("fit", help="MIMO radiation state-space fit (Cummins)",
                              description="Common-pole MIMO state-space fit of the radiation "
                              "kernel K(s) = B + i w (A - A_inf): stable, passive, K(0) = 0, "
                              "fitted on what the frequency model's outputs see of it.")
    p.add_argument("scenario", type=Path, metavar="SCENARIO",
                   help="case file, e.g. scenarios/case_M.toml")
    p.add_argument("--json", action="store_true", help="print the fit report as JSON")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png",
                   help="plot A and B fitted vs BEM for the main mode pairs into this file "
                   "(.png added to a name without a suffix; not an existing folder)")
    p.add_argument("--database", type=Path, default=None, metavar="FILE.nc",
                   help="BEM database to use (default: the cached one of the case)")
    p.add_argument("--transform", type=Path, default=None, metavar="T.npy",
                   help="Jacobian (n_basis, n_q) of the basis modes w.r.t. model coordinates")
    p.add_argument("--max-rel-error", type=float, default=0.02,
                   help="kernel error target (Frobenius) over periods 0.6-4 s of the fit on "
                   "the kernel alone, i.e. with --transform (default 0.02; otherwise only "
                   "reported)")
    p.add_argument("--method", choices=RADIATION_FITS, default=None,
                   help="spectral-factor: K = Z + Z^T from a rank-one spectral factor, passive "
                   "and symmetric by construction, every retained entry fitted to 5 %% of its "
                   "own size; common-pole: common poles, passivity by cutting planes (default: "
                   "the scenario's [run] radiation_fit, itself spectral-factor; with "
                   "--transform always common-pole)")
    p.add_argument("--max-response-error", type=float, default=1.5e-3,
                   help="target of the response rows the fit is made on: the first-order "
                   "change of each output relative to its peak (default 0.0015)")
    p.set_defaults(func=_run)
