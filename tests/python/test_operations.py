"""Operations during a run (shields.run(..., operations=[(every, fn)])): they see the bed as numpy
arrays, leave the run's files as they are without them, and can stop the run with a checkpoint."""
import numpy as np
import pandas as pd
import pytest

import shields
from conftest import assert_same_run, schedule_function


def test_operations_see_the_bed_and_change_nothing(small_config, tmp_path):
    plain = shields.run(small_config, out=tmp_path / "plain", quiet=True)
    seen = []

    def record(state):
        seen.append((state.step, state.time, state.positions, state.observables["mean_vx"]))

    counted = []
    watched = shields.run(small_config, out=tmp_path / "watched", quiet=True,
                          operations=[(100, record), (250, lambda s: counted.append(s.step))])
    assert watched.exit_code == 0
    assert_same_run(plain.dir, watched.dir)
    steps = [s for s, *_ in seen]
    last = plain.summary["steps"]
    assert steps == list(range(100, last, 100)) + ([last] if last % 100 else [])
    assert counted == list(range(250, last, 250)) + ([last] if last % 250 else [])
    # The last call saw the final state, rows in grain-id order.
    final = pd.read_csv(tmp_path / "plain" / "final_state.csv", comment="#",
                        float_precision="round_trip").sort_values("id")
    np.testing.assert_array_equal(seen[-1][2][:, 0], final["x"].to_numpy())
    np.testing.assert_array_equal(seen[-1][2][:, 1], final["y"].to_numpy())
    # And the time series at an output time is what the operation saw there.
    ts = plain.timeseries
    assert seen[-1][1] == pytest.approx(ts["t"].iloc[-1], abs=1e-12)


def test_an_operation_that_returns_false_stops_the_run_to_be_resumed(small_config, tmp_path):
    whole = shields.run(small_config, out=tmp_path / "whole", quiet=True)
    stopped = shields.run(small_config, out=tmp_path / "parts", quiet=True,
                          operations=[(10, lambda s: s.step < 300)])
    assert stopped.exit_code == 3 and stopped.checkpoint and not stopped.completed
    resumed = shields.resume(tmp_path / "parts", quiet=True)
    assert resumed.exit_code == 0
    assert_same_run(whole.dir, resumed.dir)


def test_an_exception_in_an_operation_stops_the_run_and_is_raised(small_config, tmp_path):
    kept = []

    def boom(state):
        kept.append(state)
        if state.step >= 200:
            raise ValueError("seen enough")

    with pytest.raises(ValueError, match="seen enough"):
        shields.run(small_config, out=tmp_path / "boom", quiet=True, operations=[(100, boom)])
    assert (tmp_path / "boom" / "checkpoint.bin").exists()
    with pytest.raises(shields.Error, match="valid only during the call"):
        kept[0].positions  # the run went on after the call


def test_bad_operations_are_refused_before_anything_is_written(small_config, tmp_path):
    for ops, message in [([(0, print)], "give a step interval >= 1"),
                         ([(10,)], r"\(every, callable\) pairs"),
                         ([(10, 5)], r"\(every, callable\) pairs"),
                         ([5], r"\(every, callable\) pairs")]:
        with pytest.raises(shields.Error, match=message):
            shields.run(small_config, out=tmp_path / "bad", quiet=True, operations=ops)
        assert not (tmp_path / "bad").exists()


def test_a_theta_schedule_given_protocol_b_s_steps_reproduces_its_ramp(small_config, tmp_path):
    """run.protocol = "schedule" with the (t, Θ) at which a protocol-B run raised Θ, recorded by
    an operation at every step, is that run bit for bit (final state and time series)."""
    settle = shields.run(small_config, out=tmp_path / "settle", quiet=True,
                         set={"run.protocol": "A", "run.t_max": 300.0, "model.theta": 0.0})
    assert settle.summary["status"] == "stopped"
    b_sets = {"run.start_from": settle.dir, "run.check_window": 0.5, "run.t_max": 3.0}
    changes = []

    def record(state):
        if not changes or state.theta != changes[-1][1]:
            changes.append((state.time, state.theta))

    ramp = shields.run(small_config, out=tmp_path / "b", quiet=True, operations=[(1, record)],
                       set={**b_sets, "run.protocol": "B", "run.theta_start": 0.02,
                            "run.ramp_fraction": 0.3, "run.t_hold_max": 1.0})
    assert len(changes) > 3  # the ramp raised Θ several times
    schedule = [v for t, theta in changes[1:] for v in (t, theta)]
    replay = shields.run(small_config, out=tmp_path / "s", quiet=True,
                         set={**b_sets, "run.protocol": "schedule", "model.theta": 0.02,
                              "run.theta_schedule": schedule,
                              "run.t_max": ramp.summary["simulated_time"]})
    assert replay.summary["status"] == "completed"
    assert replay.summary["steps"] == ramp.summary["steps"]
    for f in ("final_state.csv", "timeseries.csv"):
        assert (tmp_path / "s" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f


def test_a_theta_schedule_is_checked(small_config, tmp_path):
    for schedule, message in [([1.0], "an even count"), ([1.0, 0.2, 0.5, 0.3], "must increase")]:
        with pytest.raises(shields.Error, match=message):
            shields.run(small_config, out=tmp_path / "bad", quiet=True,
                        set={"run.protocol": "schedule", "run.theta_schedule": schedule})
        assert not (tmp_path / "bad").exists()


def test_a_theta_schedule_function_equals_the_table_and_resumes(small_config, tmp_path):
    """schedule=(every, fn): Θ from a Python function, the same run as the table schedule with the
    same times; stopped and resumed with the function again, the same run as uninterrupted."""
    table = [0.5, 0.4, 1.0, 0.5, 2.0, 0.2]

    theta_of = schedule_function(table, 0.3)

    by_table = shields.run(small_config, out=tmp_path / "table", quiet=True,
                           set={"run.protocol": "schedule", "run.theta_schedule": table})
    by_function = shields.run(small_config, out=tmp_path / "fn", quiet=True, schedule=(1, theta_of))
    assert by_function.exit_code == 0
    for f in ("final_state.csv", "timeseries.csv", "profiles.csv"):
        assert (tmp_path / "fn" / f).read_bytes() == (tmp_path / "table" / f).read_bytes(), f
    parts = shields.run(small_config, out=tmp_path / "parts", quiet=True, schedule=(1, theta_of),
                        stop_at_step=1500)
    assert parts.exit_code == 3
    done = shields.resume(tmp_path / "parts", quiet=True, schedule=(1, theta_of))
    assert done.exit_code == 0
    assert_same_run(tmp_path / "fn", tmp_path / "parts")


def test_a_theta_schedule_function_is_refused_where_the_protocol_sets_theta(small_config,
                                                                            tmp_path):
    with pytest.raises(shields.Error, match="needs run.protocol"):
        shields.run(small_config, out=tmp_path / "a", quiet=True, set={"run.protocol": "A"},
                    schedule=(1, lambda s: 0.2))
    assert not (tmp_path / "a").exists()

    def broken(state):
        if state.step >= 100:
            raise RuntimeError("no Θ for you")

    with pytest.raises(RuntimeError, match="no Θ for you"):
        shields.run(small_config, out=tmp_path / "b", quiet=True, schedule=(10, broken))
    assert (tmp_path / "b" / "checkpoint.bin").exists()
    with pytest.raises(shields.Error, match="schedule"):
        shields.run(small_config, out=tmp_path / "c", quiet=True, schedule=(1, lambda s: -1.0))
