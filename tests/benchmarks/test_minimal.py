"""The benchmark's calibration kernel (``benchmarks/minimal.py``) integrates the same
physics as biaxdem on the benchmark scene, so that timing it next to biaxdem is a fair
comparison."""

import copy

import numpy as np

from benchmarks import cases
from benchmarks.minimal import MinimalRun

SPEED = 0.5  # m/s: the walls reach the generated specimen within the test


def _warm_reference(tmp_path, steps=200):
    x, y, r, box, _, _ = cases.load_reference(None)  # the generated specimen
    store = cases.write_store(tmp_path / "ref.zarr", x, y, r)
    sim = cases.start_simulation(cases.make_scene("verlet", store, box, speed=SPEED))
    sim.advance(steps)
    return sim


def test_minimal_kernel_follows_biaxdem_on_the_benchmark_scene(tmp_path):
    sim = _warm_reference(tmp_path)
    run = MinimalRun(sim, SPEED)
    ours = copy.deepcopy(sim)
    run.advance(4000)
    ours.advance(4000)
    # same walls, same contacts: the two differ only in the damping velocity (half step
    # against second order) and the onset of the tangential spring
    np.testing.assert_allclose(run.wall, ours.walls.position, rtol=0, atol=1e-12)
    contacts_ours = int(np.count_nonzero(ours.neighbours.normal_force > 0.0))
    assert contacts_ours > 0
    assert abs(run.contacts() - contacts_ours) <= 0.05 * contacts_ours + 2
    drift = np.abs(run.position[:, :2] - ours.particles.position[:, :2]).max()
    assert drift < 0.01 * sim.particles.radius.min()


def test_minimal_kernel_conserves_momentum_without_walls_or_damping(tmp_path):
    sim = _warm_reference(tmp_path, steps=10)
    run = MinimalRun(sim, 0.0)
    run.material[2] = run.material[3] = 0.0  # no damping
    run.wall[:] = [-1.0, 1.0, -1.0, 1.0]  # walls out of reach
    rng = np.random.default_rng(1)
    run.velocity[:, :2] = rng.normal(0.0, 0.05, (run.radius.size, 2))
    momentum0 = (run.mass[:, None] * run.velocity[:, :2]).sum(axis=0)
    run.advance(500)
    # velocity Verlet: v(t + dt/2) is stored, a(t + dt) the last force; take the full step
    v_full = run.velocity[:, :2] + 0.5 * run.material[5] * run.acceleration[:, :2]
    momentum = (run.mass[:, None] * v_full).sum(axis=0)
    scale = (run.mass[:, None] * np.abs(run.velocity[:, :2])).sum()
    assert np.all(np.abs(momentum - momentum0) < 1e-12 * scale)
