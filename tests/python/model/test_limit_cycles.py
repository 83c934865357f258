"""Period-one gaits: the passive walker's limit cycle, and the paper's three low-level strategies
on flat ground (paper Sections II-D and III)."""

import math

import numpy as np
import pytest

import cgopt


def test_passive_walker_has_a_stable_limit_cycle_on_a_3_degree_slope(tight):
    model = cgopt.ModelParams.goswami()
    slope = math.radians(3.0)
    terrain = cgopt.Terrain.slope(-slope)
    sim = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), terrain, tight)
    # The guess is within a few cm and 0.1 rad/s of the gait; from farther away the legs do not
    # cross before the stance leg is vertical and the first step scuffs (see docs/model.md).
    fp = cgopt.find_fixed_point(sim, [-0.55, -1.05, 0.75], alpha_des=0.0, impulse=0.0)
    assert fp is not None
    assert fp.residual < 1e-9
    assert fp.stable, fp.eigenvalues
    assert np.max(np.abs(fp.eigenvalues)) < 0.9
    # The step from the fixed point, integrated again by the independent plain-Python model
    # (bench/scipy_reference.py: its own Lagrangian and impact map; here on the slope's ground line)
    # lands on the same post-collision state, so the gait and its step length (about 0.53 m)
    # are what the model's equations give, not what the C++ code happens to do.
    post, duration = _independent_passive_step(model, slope, fp.outcome.start)
    n = fp.outcome.next
    np.testing.assert_allclose(post, [n.x, n.theta1, n.theta2, n.dtheta1, n.dtheta2], rtol=0, atol=1e-8)
    assert duration == pytest.approx(fp.outcome.duration, abs=1e-8)
    assert post[0] - fp.outcome.start.x == pytest.approx(fp.step_length, abs=1e-8)
    # ... and, in mesh coordinates, is the fixed point again: P(z*) = z*.
    reference = _scipy_reference()
    w = reference.Walker(m=model.m, mh=model.mh, a=model.a, b=model.b, g=model.g)
    x2 = reference._swing_toe(w, post[1:])[0]
    np.testing.assert_allclose([x2, post[3], post[4]], fp.z, rtol=0, atol=1e-8)

    # Energy: the swing conserves it, so the kinetic energy lost at the strike must equal the
    # potential energy released by the step down the slope.
    o = fp.outcome
    pre, post = o.end, o.next
    impact_loss = cgopt.kinetic_energy(model, pre) - cgopt.kinetic_energy(model, post)
    drop = terrain.height(o.start.x) - terrain.height(o.next.x)
    released = model.total_mass * model.g * drop
    assert drop == pytest.approx(o.distance * math.tan(slope), rel=1e-12)
    assert impact_loss == pytest.approx(released, rel=1e-7)
    # ... and the post-collision kinetic energy repeats.
    assert cgopt.kinetic_energy(model, post) == pytest.approx(cgopt.kinetic_energy(model, o.start), rel=1e-8)


def _scipy_reference():
    import sys
    from pathlib import Path

    bench = str(Path(__file__).resolve().parents[3] / "bench")
    sys.path.insert(0, bench)
    try:
        import scipy_reference
    finally:
        sys.path.remove(bench)
    return scipy_reference


def _independent_passive_step(model, slope, start):
    """The passive step from post-collision state `start` on the downhill slope h(x) = -tan(slope) x,
    integrated by bench/scipy_reference.py's equations of motion (DOP853, rtol 1e-12) and ended by
    its heel strike: the swing toe, once 0.2 m ahead of the stance toe (past the legs' crossing,
    where the toe is retracted), crossing the ground line downward. Returns (post-collision
    state (x, theta1, theta2, dtheta1, dtheta2), step duration)."""
    from scipy.integrate import solve_ivp

    ref = _scipy_reference()
    w = ref.Walker(m=model.m, mh=model.mh, a=model.a, b=model.b, g=model.g)
    rhs = ref._passive_rhs(w)

    def ahead(t, y):
        return ref._swing_toe(w, y)[0] - 0.2

    def clearance(t, y):  # of the swing toe above the ground line, the stance toe on it
        dx, dy = ref._swing_toe(w, y)
        return dy + dx * math.tan(slope)

    ahead.terminal, ahead.direction = True, 1.0
    clearance.terminal, clearance.direction = True, -1.0
    y0 = [start.theta1, start.theta2, start.dtheta1, start.dtheta2]
    first = solve_ivp(rhs, (0.0, 3.0), y0, method="DOP853", rtol=1e-12, atol=1e-13, events=ahead)
    t1, y1 = first.t_events[0][0], first.y_events[0][0]
    assert clearance(t1, y1) > 0.0  # clear of the ground there: the strike is still to come
    second = solve_ivp(rhs, (t1, 3.0), y1, method="DOP853", rtol=1e-12, atol=1e-13, events=clearance)
    t2, y2 = second.t_events[0][0], second.y_events[0][0]
    return np.array(ref.heel_strike(w, (start.x, *y2), 0.0)), t2


def test_passive_walker_cannot_walk_on_flat_ground(tight):
    model = cgopt.ModelParams.goswami()
    terrain = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), terrain, tight)
    assert cgopt.find_fixed_point(sim, [-0.5, -1.1, 0.7], alpha_des=0.0, impulse=0.0) is None


def stable_gait(sim, z0, alpha, impulse):
    fp = cgopt.find_fixed_point(sim, z0, alpha_des=alpha, impulse=impulse)
    return fp if fp is not None and fp.stable else None


def test_pd_plus_toe_off_has_stable_gaits_for_a_range_of_set_points(paper_model, tight):
    terrain = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(paper_model, cgopt.ControlParams(), terrain, tight)
    stable = {}
    z = [-0.49, -1.03, 0.65]
    for deg in (30, 31, 32, 33, 34, 35):
        fp = stable_gait(sim, z, math.radians(deg), 2.0)
        assert fp is not None, f"no stable gait at alpha_des = {deg} deg"
        stable[deg] = fp
        z = fp.z  # continuation
    # Larger set points give longer steps on flat ground.
    lengths = [stable[d].step_length for d in sorted(stable)]
    assert all(a < b for a, b in zip(lengths, lengths[1:]))
    # The PD law regulates the inter-leg angle: at the strike alpha is near its set point.
    for deg, fp in stable.items():
        assert abs(fp.outcome.end.alpha - math.radians(deg)) < math.radians(6)


def search_gait(sim, alpha, impulse):
    """A stable gait reached from a small grid of post-collision states by iterating the map."""
    for x2 in np.linspace(-0.85, -0.15, 6):
        for d1 in np.linspace(-3.0, -0.4, 6):
            for d2 in np.linspace(-0.1, 5.1, 6):
                fp = stable_gait(sim, [x2, d1, d2], alpha, impulse)
                if fp is not None:
                    return fp
    return None


def longest_walk(sim, alpha, impulse, limit=200):
    """The longest run of steps from a small grid of post-collision states, with its step records."""
    best = (0, [], None)
    for x2 in np.linspace(-0.85, -0.15, 6):
        for d1 in np.linspace(-3.0, -0.4, 6):
            for d2 in np.linspace(-0.1, 5.1, 6):
                z, steps = np.array([x2, d1, d2]), []
                while len(steps) < limit:
                    zn, o = cgopt.return_map(sim, z, alpha, impulse)
                    steps.append(o)
                    if zn is None:
                        break
                    z = zn
                n = sum(o.ok for o in steps)
                if n > best[0]:
                    best = (n, steps, steps[-1].failure)
    return best


def test_toe_off_alone_walks_only_a_few_steps_before_it_scuffs_with_the_toe_extended_at_vertical(tight):
    # Without hip torque the swing is time-reversible, so a period-one gait is symmetric: the legs
    # would cross exactly as the stance leg passes vertical, on the boundary beyond which an
    # extended toe sweeps through the ground. The walker converges onto that boundary and trips.
    # (With a telescoping toe the cycle exists: test_model_options.)
    terrain = cgopt.Terrain.flat()
    model = cgopt.ModelParams(toe_extension="at_vertical")
    sim = cgopt.StepSimulator(model, cgopt.ControlParams.passive(), terrain, tight)
    for P in (0.8, 1.2, 2.0):
        n, steps, failure = longest_walk(sim, 0.0, P)
        assert 3 <= n < 30, (P, n)
        assert failure == "scuff"
    # At a small impulse it converges slowly onto the boundary: how long before mid-step the legs
    # cross (half the step time minus the gate time) shrinks toward zero, then it trips.
    n, steps, failure = longest_walk(sim, 0.0, 0.4)
    margins = [o.duration / 2 - o.gate_time for o in steps if o.ok]
    assert n >= 30 and abs(margins[-1]) < 1e-4
    # With neither hip torque nor toe-off the impact losses are never made up: the steps shrink.
    n, steps, _ = longest_walk(sim, 0.0, 0.0, limit=40)
    lengths = [o.distance for o in steps if o.ok][5:]
    assert all(b < a for a, b in zip(lengths, lengths[1:]))


def test_a_fixed_action_walks_for_a_minute_on_flat_ground(paper_model):
    terrain = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(paper_model, cgopt.ControlParams(), terrain)
    s0 = cgopt.WalkerState.from_mesh(paper_model, terrain, 0.0, -0.49, -1.03, 0.65)
    trial = cgopt.run_trial(sim, s0, cgopt.Action(math.radians(30), 2.0), cgopt.TrialParams(duration=60.0))
    assert not trial.fell
    assert trial.time >= 60.0
    assert trial.distance == pytest.approx(sum(s.outcome.distance for s in trial.steps), rel=1e-12)
    assert trial.distance > 40.0


def test_pd_alone_has_a_stable_gait_with_short_steps(paper_model, tight):
    # Without toe-off the hip torque alone must make up the impact loss: only short steps work.
    terrain = cgopt.Terrain.flat()
    sim = cgopt.StepSimulator(paper_model, cgopt.ControlParams(), terrain, tight)
    fp = stable_gait(sim, [-0.16, -0.45, 0.03], math.radians(10), 0.0)
    assert fp is not None
    assert fp.step_length < 0.25
    assert stable_gait(sim, [-0.49, -1.03, 0.65], math.radians(30), 0.0) is None
