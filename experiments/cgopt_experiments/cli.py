"""cgopt-experiments: the paper's studies from the shell (docs/results.md).

    cgopt-experiments paper          [--quick] [--out DIR] [--docs DIR] [--only SECTION ...] [--publish-only]
                                     [--lanes 2]
    cgopt-experiments strategies     [--quick] [--out DIR] [--mesh N1xN2xN3xN4] [--strategies ...]
    cgopt-experiments one_step       [--quick] [--out DIR] [--mesh ...] [--one-step-scales 1 0.25 0.1]
    cgopt-experiments rough_limits   [--quick] [--out DIR] [--rough-scales 1 0.25]
    cgopt-experiments interpolation  [--quick] [--out DIR] [--mesh ...] [--starts 200]
    cgopt-experiments scan           [--quick] [--out DIR] [--mesh 35x15x14x14] [--iterations 3]
                                     [--scan-strategies pd_toe pd_only] [--scan-terrains rough ...]
    cgopt-experiments gaits          [--quick] [--out DIR]   (flat-ground period-one gaits)
    cgopt-experiments airborne       [--quick] [--out DIR]   (mesh states a toe-off lifts)
    cgopt-experiments ledger         [--quick] [--out DIR] [--mesh ...] [--one-step-scales ...]
    cgopt-experiments forensics      [--quick] [--out DIR] [--mesh 70x15x14x14] [--check-mesh 140x15x14x14 ...]
                                     [--variants NAME ...] [--check-variants NAME ...]
                                     (the paper's observations per model variant, docs/forensics.md)
    cgopt-experiments actuation      [--quick] [--out DIR] [--mesh 70x15x14x14] [--p-max 2 3 4 6]
                                     [--torque-windows ...] [--torque-limits none half_peak] [--iterations 3]
                                     (the largest rough-preset scale walked per actuation option)
    cgopt-experiments cost_of_transport [--quick] [--out DIR] [--mesh 35x15x14x14] [--work-weights 0 0.5 ...]
                                     [--cot-terrains flat rough:0.25 rough:0.5]
                                     (cost-of-transport policies' Pareto front, docs/actuation.md)
    cgopt-experiments cost_of_transport_slopes [--quick] [--out DIR] [--work-weights 0 0.5 ...]
                                     [--cot-slope-sds 1 2]
                                     (the same policies on random slopes, against their MFPT)
    cgopt-experiments unreachable    [--quick] [--out DIR] [--mesh 70x15x14x14]
                                     (unreachable mesh nodes as falls or as no information, docs/variable_mesh.md)
    cgopt-experiments metastability  [--quick] [--out DIR]   (MFPT on stochastic slopes, docs/metastability.md)
    cgopt-experiments rimless_wheel  [--quick] [--out DIR]   (the wheel's exact MFPT check, docs/rimless_wheel.md)
    cgopt-experiments rimless_refinement [--quick] [--out DIR]   (the wheel's chain on a refined mesh,
                                     docs/variable_mesh.md)
    cgopt-experiments compass_gait_refinement [--quick] [--out DIR]   (the compass gait's chain on a
                                     refined mesh against uniform ones and Monte Carlo, docs/variable_mesh.md)
    cgopt-experiments refinement     [--quick] [--out DIR]   (issue 25's stochastic cases: refined and uniform
                                     chains against Monte Carlo walks, docs/variable_mesh.md)
    cgopt-experiments refinement_mdp [--quick] [--out DIR] [--refine-terrains rough:0.5 rough:1 piecewise_gaps]
                                     [--refine-criteria value policy_and_fall] [--refine-budgets 1 2 4]
                                     (issue 25's deterministic problems: the optimal policy on refined and
                                     uniform meshes, trials from the cycle starts, docs/variable_mesh.md)
    cgopt-experiments all            [--quick] [--out DIR]
    every study: [--toe-extension at_vertical|when_clear] [--toe-off sequential|simultaneous|unchecked]

`paper` runs every study of docs/results.md as documented there (both toe conventions, the paper's
140x15x14x14 mesh where it says so, the scan's and toe-off models' own meshes;
experiments/cgopt_experiments/paper.py lists the runs) into --out (runs/paper), then rewrites docs/data/<section>/,
the figures of docs/figures/ and the tables between the `<!-- cgopt-experiments:... -->` markers
of docs/results.md from the results (--docs, default docs; with --quick, <out>/docs). Transitions
are shared between the studies in memory (--memory-gb, per lane), and kept in --cache DIR if given.
The jobs of the two toe extensions, which share no transitions, run at once in two processes
(--lanes 1: one after the other); the command prints the time each study took at the end.

A single study defaults to a 70x15x14x14 mesh (the scan to 35x15x14x14;
flat ground always uses 4 X1m nodes) and writes <out>/<study>/results.csv, results.md and figures;
transitions are cached in <out>/cache/ (cg_solve's cache semantics, cgopt_experiments/solving.py),
so a rerun only re-solves and re-simulates. --quick runs a small-mesh smoke version.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cgopt

from . import STUDIES, paper
from .solving import Context, TransitionsStore, log
from .vocabulary import model_params, parse_mesh


def _mesh(text: str):
    try:
        return parse_mesh(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def parser() -> argparse.ArgumentParser:
    default_model = model_params()
    ap = argparse.ArgumentParser(
        prog="cgopt-experiments", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("experiment", choices=list(STUDIES) + ["all", "paper"])
    ap.add_argument("--quick", action="store_true", help="small-mesh smoke version")
    ap.add_argument(
        "--out", type=Path, default=None, help="results folder (runs/experiments; paper: runs/paper)"
    )
    ap.add_argument(
        "--cache", type=Path, default=None, help="transitions cache folder (default <out>/cache; paper: none)"
    )
    ap.add_argument("--no-cache", action="store_true", help="keep no transitions files")
    ap.add_argument(
        "--memory-gb",
        type=float,
        default=4.0,
        help="transitions kept in memory for the next studies [GB] (default 4)",
    )
    ap.add_argument("--threads", type=int, default=0, help="transition build threads (0: every core)")
    ap.add_argument("--mesh", type=_mesh, default=None, help="mesh counts N1xN2xN3xN4")
    ap.add_argument("--starts", type=int, default=None, help="interpolation: number of starts")
    ap.add_argument("--starts-top", type=int, default=5, help="trials start from the k best nodes")
    ap.add_argument("--iterations", type=int, default=None, help="scan: bisection halvings")
    ap.add_argument("--scan-hi", type=float, default=1.0, help="scan: first upper scale tried")
    ap.add_argument("--scan-strategies", nargs="*", default=None)
    ap.add_argument(
        "--scan-terrains",
        nargs="*",
        default=None,
        help="presets, or family:<name> for cgopt.make_terrain families",
    )
    ap.add_argument("--no-gif", action="store_true")
    ap.add_argument(
        "--strategies",
        nargs="*",
        default=None,
        help="strategies: only these strategies (default: all of STRATEGY_CASES)",
    )
    ap.add_argument(
        "--variants",
        nargs="*",
        default=None,
        metavar="NAME",
        help="forensics: only these variants (forensics.VARIANTS and PAIRS; default: all)",
    )
    ap.add_argument(
        "--check-variants",
        nargs="*",
        default=None,
        metavar="NAME",
        help="forensics: the variants whose (iv)-(viii) --check-mesh repeats (default: the paper's model; "
        "all: every variant run)",
    )
    ap.add_argument(
        "--check-mesh",
        type=_mesh,
        nargs="*",
        default=None,
        help="forensics: finer meshes for (iv)-(viii) (default 140x15x14x14; the option alone: none)",
    )
    ap.add_argument("--p-max", type=float, nargs="*", default=None, help="actuation: largest impulses P_max")
    ap.add_argument(
        "--work-weights",
        type=float,
        nargs="*",
        default=None,
        help="cost_of_transport(_slopes): the objective's work weights lambda (default 0 0.5 1 2 4 8)",
    )
    ap.add_argument(
        "--cot-terrains",
        nargs="*",
        default=None,
        help="cost_of_transport: flat and/or rough:<scale> (default flat rough:0.25 rough:0.5)",
    )
    ap.add_argument(
        "--refine-terrains",
        nargs="*",
        default=None,
        help="refinement_mdp: <preset>[:<scale>] (default rough:0.5 rough:1 piecewise_gaps)",
    )
    ap.add_argument(
        "--refine-criteria",
        nargs="*",
        default=None,
        choices=["value", "policy_and_fall", "policy", "fall"],
        help="refinement_mdp: refine_mdp's criteria (default value policy_and_fall)",
    )
    ap.add_argument(
        "--refine-budgets",
        type=int,
        nargs="*",
        default=None,
        help="refinement_mdp: budgets in multiples of the paper mesh's nodes (default 1 2 4)",
    )
    ap.add_argument(
        "--cot-slope-sds",
        type=float,
        nargs="*",
        default=None,
        help="cost_of_transport_slopes: slope SDs [deg] of the random slopes (default 1 2)",
    )
    ap.add_argument(
        "--torque-windows",
        nargs="*",
        default=None,
        choices=cgopt.TorqueWindow.names(),
        help="actuation: hip-torque windows (default: all three)",
    )
    ap.add_argument(
        "--torque-limits",
        nargs="*",
        default=None,
        choices=["none", "half_peak"],
        help="actuation: torque limits (half_peak: half the paper's flat-gait peak |tau|)",
    )
    ap.add_argument(
        "--one-step-scales",
        type=float,
        nargs="*",
        default=[1.0, 0.25, 0.1],
        help="one_step, ledger: scales of the rough preset",
    )
    ap.add_argument(
        "--rough-scales",
        type=float,
        nargs="*",
        default=[1.0],
        help="rough_limits: scales of the rough preset",
    )
    ap.add_argument(
        "--toe-extension",
        choices=cgopt.ToeExtension.names(),
        default=default_model.toe_extension,
        help="when the swing toe extends (docs/model.md; paper: both)",
    )
    ap.add_argument(
        "--toe-off",
        choices=cgopt.ToeOffModel.names(),
        default=default_model.toe_off,
        help="the toe-off's impulse model (docs/model.md; paper: as documented)",
    )
    ap.add_argument(
        "--docs",
        type=Path,
        default=None,
        help="paper: the docs folder to rewrite (default docs; with --quick <out>/docs)",
    )
    ap.add_argument(
        "--only",
        nargs="*",
        default=None,
        metavar="SECTION",
        help=f"paper: only these sections ({', '.join(paper.SECTIONS)})",
    )
    ap.add_argument(
        "--publish-only",
        action="store_true",
        help="paper: rewrite the docs from the results already in --out, running nothing",
    )
    ap.add_argument(
        "--lanes",
        type=_at_least_one,
        default=2,
        help="paper: run the jobs of the two toe extensions at once, in two processes (1: one after "
        "the other; the results are the same)",
    )
    return ap


def _at_least_one(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def _picked(args, **attributes: str) -> dict:
    """{keyword: args.<attribute>} for each keyword=attribute given."""
    return {k: getattr(args, a) for k, a in attributes.items()}


def study_options(name: str, args) -> dict:
    """The keyword arguments of one study's run() from the command line."""
    if name in ("strategies",):
        return {"mesh": args.mesh, "strategies": args.strategies, "gif": not args.no_gif}
    if name in ("one_step", "ledger"):
        return _picked(args, mesh="mesh", scales="one_step_scales")
    if name == "interpolation":
        return _picked(args, mesh="mesh", starts="starts")
    if name == "rough_limits":
        return _picked(args, mesh="mesh", scales="rough_scales")
    if name == "forensics":
        return _picked(
            args, mesh="mesh", variants="variants", check_meshes="check_mesh", check_variants="check_variants"
        )
    if name == "actuation":
        return _picked(
            args,
            mesh="mesh",
            p_max="p_max",
            windows="torque_windows",
            limits="torque_limits",
            iterations="iterations",
        )
    if name == "cost_of_transport":
        return _picked(args, mesh="mesh", work_weights="work_weights", terrains="cot_terrains")
    if name == "refinement_mdp":
        return _picked(args, terrains="refine_terrains", criteria="refine_criteria", budgets="refine_budgets")
    if name == "unreachable":
        return _picked(args, mesh="mesh")
    if name == "cost_of_transport_slopes":
        return _picked(args, work_weights="work_weights", slope_sds="cot_slope_sds")
    if name == "scan":
        return _picked(
            args,
            mesh="mesh",
            iterations="iterations",
            max_scale="scan_hi",
            strategies="scan_strategies",
            terrains="scan_terrains",
        )
    return {}


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    is_paper = args.experiment == "paper"
    out = args.out or Path("runs/paper" if is_paper else "runs/experiments")
    cache = None if args.no_cache else (args.cache or (None if is_paper else out / "cache"))
    store = TransitionsStore(cache, memory_bytes=int(args.memory_gb * 2**30), threads=args.threads)
    ctx = Context(
        model=model_params(args.toe_extension, args.toe_off), store=store, starts_top=args.starts_top
    )
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    if is_paper:
        jobs = paper.select(args.only)
        if not args.publish_only:
            paper.run_plan(ctx, out, jobs, quick=args.quick, lanes=args.lanes)
        paper.publish(out, args.docs or (out / "docs" if args.quick else Path("docs")), jobs, log=log)
    else:
        log(f"model: toe_extension = {args.toe_extension}, toe_off = {args.toe_off}")
        for name in STUDIES if args.experiment == "all" else [args.experiment]:
            STUDIES[name](ctx, out, quick=args.quick, **study_options(name, args))
    log(f"done in {time.time() - t0:.0f} s; results in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
