"""Simulation.view(): zero-copy, read-only views of the engine's arrays in its internal order,
valid until the next step or set_state, never dangling (docs/python.md, "Views")."""
import gc

import numpy as np
import pytest

import shields


def by_id(view, a):
    return a[np.argsort(view.ids)]


def test_a_view_equals_the_copies_and_is_read_only(small_config):
    sim = shields.Simulation(small_config)
    sim.step(2000)
    assert sim.neighbor_list_builds > 1  # the engine has re-sorted its grains
    v = sim.view()
    assert isinstance(v, shields.EngineView) and v.valid and v.step == sim.step_count
    assert np.array_equal(by_id(v, v.ids), sim.ids)
    assert np.array_equal(by_id(v, v.x), sim.positions[:, 0])
    assert np.array_equal(by_id(v, v.y), sim.positions[:, 1])
    assert np.array_equal(by_id(v, v.vx), sim.velocities[:, 0])
    assert np.array_equal(by_id(v, v.vy), sim.velocities[:, 1])
    assert np.array_equal(by_id(v, v.fx), sim.forces[:, 0])
    assert np.array_equal(by_id(v, v.fy), sim.forces[:, 1])
    assert np.array_equal(by_id(v, v.species), sim.species)
    x = v.x
    assert x.dtype == np.float64 and v.ids.dtype == np.int64 and x.shape == (sim.n,)
    assert not x.flags.writeable and not x.flags.owndata
    with pytest.raises(ValueError, match="read-only"):
        x[0] = 1.0
    with pytest.raises(ValueError):
        x.flags.writeable = True  # not its own memory: numpy refuses
    # Zero-copy: two accesses show the same memory.
    assert np.shares_memory(v.x, x)


def test_a_view_is_refused_after_a_step_and_its_arrays_stay_alive(small_config):
    sim = shields.Simulation(small_config)
    sim.step(100)
    v = sim.view()
    x, ids = v.x, v.ids
    sim.step(1)
    assert not v.valid
    with pytest.raises(shields.Error, match="taken at step 100; the simulation is at step 101"):
        v.x
    with pytest.raises(shields.Error, match="take a new view"):
        v.check()
    # The arrays taken before keep the engine alive (their base holds the Simulation).
    copy = x.copy()
    del sim, v
    gc.collect()
    assert x.base is not None and x.shape == copy.shape and np.isfinite(x).all()
    assert ids.min() >= 0


def test_set_state_invalidates_views_and_keeps_their_memory(small_config):
    sim = shields.Simulation(small_config)
    sim.step(50)
    v = sim.view()
    x = v.x
    old = x.copy()
    p = sim.positions
    p[:, 1] += 0.01
    sim.set_state(positions=p)
    assert not v.valid
    with pytest.raises(shields.Error, match="before a set_state"):
        v.y
    # The replaced engine's memory lives as long as the arrays: the old values, untouched.
    assert np.array_equal(x, old)
    w = sim.view()
    assert np.array_equal(by_id(w, w.y), p[:, 1])


def test_views_inside_the_operations_of_a_run(small_config):
    sim = shields.Simulation(small_config)
    checked, kept = [], []

    def compare(state):
        v = sim.view()
        assert v.step == state.step
        assert np.array_equal(by_id(v, v.x), state.positions[:, 0])
        assert np.array_equal(by_id(v, v.vy), state.velocities[:, 1])
        checked.append(state.step)
        kept.append(v)

    sim.run(operations=[(250, compare)])
    assert len(checked) > 3
    assert not kept[0].valid and kept[-1].valid  # the last call saw the final state
    with pytest.raises(shields.Error, match="take a new view"):
        kept[0].x
