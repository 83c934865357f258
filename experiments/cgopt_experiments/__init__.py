"""The experiments of Byl & Tedrake 2008 (ICRA), Sections III and IV, on this project's model.

The paper's vocabulary (strategies, terrains, meshes, claims: :mod:`.vocabulary`), how the studies
get transitions, solve and walk (:mod:`.solving`), the terrain scan's bisection (:mod:`.scan`),
result tables (:mod:`.tables`), one module per study, and the paper as one plan
(:mod:`.paper`). The command ``cgopt-experiments`` (:mod:`.cli`) runs them; docs/results.md
holds their results beside the paper's claims.

Python orchestrates and draws; every number comes from the cgopt core (build_transitions,
value_iteration, walking_set, run_trial, trial_metrics, terrain_stats). The model is never changed
here: the strategies are the paper's three low-level controllers with the paper's gains.

Conventions (docs/results.md): a policy trial starts from a mesh node of largest value (the first of
the `starts_top` highest-value nodes that walks longest is reported as "best of k"; "argmax" is the
single best node); "walks" means a trial reached the full duration without a fall.

    import cgopt_experiments as ex
    ctx = ex.Context(model=ex.model_params(cgopt.ToeExtension.when_clear))
    control, actions = ex.strategy("pd_toe")
    s = ex.solve(ctx, ex.terrain_of("flat_gaps"), control, actions, (35, 8, 8, 8))
    first, (node, best) = ex.best_trial(s, "lookahead", 60.0, 5)
"""

from . import (  # noqa: E402
    actuation,
    airborne,
    cost_of_transport,
    forensics,
    gaits,
    interpolation,
    ledger,
    one_step,
    refinement,
    refinement_mdp,
    rough_limits,
    scan,
    strategies,
    unreachable,
)
from .interpolation import gap_study  # noqa: F401
from .scan import bisect_scale, walks_at  # noqa: F401
from .solving import (  # noqa: F401
    Context,
    Obtained,
    Solved,
    TransitionsStore,
    best_trial,
    controller,
    fmt_breakdown,
    log,
    outcome_breakdown,
    quiet,
    solve,
    start_state,
    top_nodes,
    trial_summary,
)
from .tables import read_table, replace_marked, write_table  # noqa: F401
from .vocabulary import (  # noqa: F401
    DEFAULT_MESH,
    PAPER_CLAIM,
    PAPER_MESH,
    QUICK_MESH,
    STRATEGY_CASES,
    STRATEGY_LABEL,
    counts_for,
    failure_name,
    mesh_name,
    mesh_spec,
    model_params,
    paper_alphas,
    parse_mesh,
    strategy,
    terrain_of,
    terrain_statistics,
)


def _metastability(ctx, out, quick=False):
    """The stochastic-terrain study: <out>/metastability/results.json and figures (imported on use,
    since it also runs as ``python -m cgopt_experiments.metastability``)."""
    from .metastability import study

    return study(ctx, out, quick)


def _cost_of_transport_slopes(ctx, out, quick=False, work_weights=None, slope_sds=None):
    """Cost-of-transport policies on random slopes against their MFPT (imported on use: it uses the
    metastability study's walkers)."""
    from .cost_of_transport_slopes import run

    return run(ctx, out, quick, work_weights, slope_sds)


def _rimless_wheel(ctx, out, quick=False):
    """The rimless wheel's exact check of the MFPT machinery (docs/rimless_wheel.md):
    <out>/rimless_wheel/results.json, results.md and its figure (the wheel has no contact
    conventions: ctx is not used)."""
    from .rimless_wheel import study

    return study(out / "rimless_wheel", quick)


def _rimless_refinement(ctx, out, quick=False):
    """The rimless wheel's chain on a refined mesh against the uniform mesh (docs/variable_mesh.md):
    <out>/rimless_refinement/results.json, results.md and its figure (ctx is not used)."""
    from .rimless_refinement import study

    return study(out / "rimless_refinement", quick)


def _compass_gait_refinement(ctx, out, quick=False):
    """The compass gait's stochastic chain on refined and uniform meshes against Monte Carlo walks
    (docs/variable_mesh.md): <out>/compass_gait_refinement/results.json and results.md (ctx's log only)."""
    from .compass_gait_refinement import study

    return study(out, quick, log=ctx.log)


#: The studies by the name the command and docs/results.md use: name -> run(ctx, out, quick=False, ...),
#: which writes <out>/<name>/results.csv, results.md and figures and returns the rows.
STUDIES = {
    "strategies": strategies.run,
    "one_step": one_step.run,
    "rough_limits": rough_limits.run,
    "interpolation": interpolation.run,
    "scan": scan.run,
    "gaits": gaits.run,
    "airborne": airborne.run,
    "ledger": ledger.run,
    "forensics": forensics.run,  # the paper's observations under each model variant
    "actuation": actuation.run,  # the actuation frontier on the rough preset (issue 28)
    "cost_of_transport": cost_of_transport.run,  # cost-of-transport policies' Pareto front (issue 28)
    "cost_of_transport_slopes": _cost_of_transport_slopes,  # the same on random slopes, against MFPT
    "unreachable": unreachable.run,  # unreachable mesh nodes as falls or as no information (issue 25)
    "metastability": _metastability,  # docs/metastability.md
    "rimless_wheel": _rimless_wheel,  # docs/rimless_wheel.md
    "rimless_refinement": _rimless_refinement,  # docs/variable_mesh.md
    "compass_gait_refinement": _compass_gait_refinement,  # docs/variable_mesh.md
    "refinement": refinement.run,  # issue 25's stochastic cases, refined against uniform and the walks
    "refinement_mdp": refinement_mdp.run,  # issue 25's deterministic problems, refined against uniform
}
