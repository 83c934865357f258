"""The default job (configs/default.ini) does what its comment says: on the rough terrain at half its
height the optimal policy walks the trial's whole duration from the mesh node of largest value,
where a fixed set point of the same walker falls within seconds."""

import configparser
import math
from pathlib import Path

import numpy as np
import pytest

import cgopt

DEFAULT = Path(__file__).resolve().parents[3] / "configs" / "default.ini"

#: The test's mesh: X1m nodes 10 cm apart instead of the default's 5 cm (70 instead of 140; the
#: other axes as the default's), so the build has half the default's 8.6 M rows. Coarser meshes do
#: not walk this terrain (measured at scale 0.5: 35 X1m nodes fall after 20 steps, and so do 60, at
#: 8.75 s; 70 x 12 x 10 x 10 after 18, 70 x 8 x 8 x 8 after 10).
TEST_COUNTS = [70, 15, 14, 14]


def test_the_default_configuration_is_the_rough_terrain_with_the_policy_from_its_best_node():
    cfg = cgopt.load_config(DEFAULT)
    x = np.linspace(0.0, 7.0, 701)
    rough_half = cgopt.terrain_preset("rough", 0.5).terrain
    np.testing.assert_array_equal(cfg.terrain().height(x), rough_half.height(x))
    resolved = configparser.ConfigParser(inline_comment_prefixes=(";",))
    resolved.read_string(cfg.to_ini())
    assert resolved["trial"]["controller"] == "policy_barycentric"
    assert resolved["trial"]["start"] == "best_node"
    assert list(cfg.mesh.count) == [140, 15, 14, 14] and cfg.trial.duration == 60


@pytest.mark.slow
def test_the_default_configuration_walks_its_stated_duration_on_the_test_mesh(tmp_path):
    cfg = cgopt.load_config(DEFAULT)
    cfg.mesh = cgopt.MeshSpec(TEST_COUNTS, cfg.mesh.min, cfg.mesh.max)
    run = cgopt.run(cfg, tmp_path / "run", threads=2)
    trial = run.summary["trial"]
    assert not trial["fell"], trial
    assert trial["time"] >= cfg.trial.duration
    assert run.summary["solve"]["converged"]


def test_on_the_default_terrain_a_fixed_set_point_falls_within_seconds():
    # The same walker (PD + the 2 kg m/s toe-off) with one set point for every step, from the
    # flat-ground 30-degree gait's post-collision velocities at stance positions 25 cm apart over the
    # period: without a choice of footholds nothing walks 10 s (at most 5.0 s, 7 steps, measured).
    cfg = cgopt.load_config(DEFAULT)
    terrain = cfg.terrain()
    sim = cgopt.StepSimulator(cfg.model, cfg.control, terrain, cfg.simulator)
    longest = 0.0
    for x1 in np.arange(0.0, terrain.period, 0.25):
        s0 = cgopt.WalkerState.from_mesh(cfg.model, terrain, float(x1), -0.49, -1.03, 0.65)
        for deg in range(15, 46, 3):
            action = cgopt.Action(math.radians(deg), 2.0)
            trial = cgopt.run_trial(sim, s0, action, cgopt.TrialParams(duration=60))
            assert trial.fell
            longest = max(longest, trial.time)
    assert longest < 10.0
