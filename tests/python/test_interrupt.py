"""Ctrl-C (SIGINT) during shields.run and Simulation.step: KeyboardInterrupt after the checkpoint
the CLI would write, and the checkpoint resumes bit for bit. Each interrupted call runs in a child
interpreter, signalled once it is under way."""
import os
import signal
import time

import numpy as np
import pytest

import shields
from conftest import assert_same_run, cli, run_python


def wait_for(predicate, proc, timeout=60):
    end = time.time() + timeout
    while not predicate():
        if proc.poll() is not None:
            raise AssertionError(f"child ended early: {proc.communicate()}")
        if time.time() > end:
            proc.kill()
            raise AssertionError("timed out")
        time.sleep(0.02)


def rows(path):
    try:
        with open(path) as f:
            return sum(1 for _ in f)
    except FileNotFoundError:
        return 0


def test_ctrl_c_during_run_checkpoints_and_resumes_bitwise(tmp_path, small_config):
    out = tmp_path / "py"
    sets = {"run.t_max": 150.0}  # ~0.2 M steps: well under way when the signal comes
    child = run_python(f"""
import os, signal, time, shields
try:
    shields.run({small_config!r}, out={str(out)!r}, set={sets!r}, quiet=True)
    print("finished")
except KeyboardInterrupt as e:
    print("KeyboardInterrupt:", e)
# Python's own SIGINT handling is back after the call.
try:
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(5)
    print("not interrupted")
except KeyboardInterrupt:
    print("python handler back")
""")
    wait_for(lambda: rows(out / "timeseries.csv") >= 3, child)  # two rows: under way
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=120)
    assert "KeyboardInterrupt: run stopped; checkpoint written" in stdout, (stdout, stderr)
    assert "python handler back" in stdout, (stdout, stderr)
    assert (out / "checkpoint.bin").exists() and not (out / "summary.json").exists()
    r = shields.resume(out, quiet=True)
    assert r.completed
    cli("run", small_config, "--set", "run.t_max=150", "--out", tmp_path / "cli", "-q")
    assert_same_run(out, tmp_path / "cli")


def test_ctrl_c_during_step_checkpoints_and_resumes_bitwise(tmp_path, small_config):
    ckpt = tmp_path / "interrupted.bin"
    child = run_python(f"""
import shields
sim = shields.Simulation({small_config!r}, interrupt_checkpoint={str(ckpt)!r})
sim.step(10)
print("ready", flush=True)
try:
    sim.step(10**9)
except KeyboardInterrupt:
    print("stopped", sim.step_count, flush=True)
sim.step(3)  # still usable
print("after", sim.step_count, flush=True)
""")
    assert child.stdout.readline().strip() == "ready"
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=60)
    lines = stdout.split()
    assert lines[0] == "stopped", (stdout, stderr)
    stopped_at = int(lines[1])
    assert stopped_at > 10 and lines[2:] == ["after", str(stopped_at + 3)]
    assert "checkpoint written to" in stderr
    resumed = shields.Simulation.from_checkpoint(ckpt)
    assert resumed.step_count == stopped_at
    resumed.step(400)
    direct = shields.Simulation(small_config)
    direct.step(stopped_at + 400)
    assert np.array_equal(resumed.positions, direct.positions)
    assert np.array_equal(resumed.velocities, direct.velocities)


SWEEP_PLAN = """
[sweep]
name = "interrupted"
seed = 3

[system]
n = 60
width = 10.0

[run]
protocol = "fixed"
t_max = 120.0

[output]
timeseries_interval = 0.5

[[axis]]
param = "model.theta"
values = [0.1, 0.2]
"""


def test_ctrl_c_during_sweep_then_the_same_call_resumes(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(SWEEP_PLAN)
    out = tmp_path / "sw"
    child = run_python(f"""
import shields
try:
    shields.sweep({str(plan)!r}, out={str(out)!r}, jobs=2, quiet=True)
    print("finished")
except KeyboardInterrupt as e:
    print("KeyboardInterrupt:", e)
""")
    series = lambda: [rows(d / "timeseries.csv") for d in (out / "runs").glob("*")] \
        if (out / "runs").exists() else []
    wait_for(lambda: len(series()) == 2 and min(series()) >= 3, child)
    child.send_signal(signal.SIGINT)
    stdout, stderr = child.communicate(timeout=120)
    assert "KeyboardInterrupt: sweep stopped" in stdout, (stdout, stderr)
    assert len(list(out.glob("runs/*/checkpoint.bin"))) == 2
    res = shields.sweep(plan, out=out, jobs=2, quiet=True)
    cat = res.catalog
    assert res.exit_code == 0 and (cat["state"] == "done").all() and (cat["resumes"] == 1).all()
    # Each resumed run is the run `shields run` makes of its configuration, uninterrupted.
    run_id = cat["id"][0]
    config = tmp_path / "one.toml"
    config.write_text(cli("plan", plan, "--config", run_id).stdout)
    cli("run", config, "--out", tmp_path / "direct", "-q")
    assert_same_run(out / "runs" / run_id, tmp_path / "direct")


# Issue 37, group 6: _thread.interrupt_main() (an IDE's Ctrl-C) sets Python's own pending
# interrupt without a signal; the run loop's and the sweep's polls see it within a second.
def test_interrupt_main_stops_run_within_a_second(tmp_path, small_config):
    out = tmp_path / "im"
    child = run_python(f"""
import _thread, threading, time, shields
t0, started = [None], [False]
def interrupt():
    t0[0] = time.monotonic()
    _thread.interrupt_main()
def start(state):
    if not started[0] and state.step >= 2000:
        started[0] = True
        threading.Timer(0.3, interrupt).start()
try:
    shields.run({small_config!r}, out={str(out)!r}, set={{"run.t_max": 1e5}}, quiet=True,
                operations=[(1000, start)])
    print("finished")
except KeyboardInterrupt as e:
    print("KeyboardInterrupt after", time.monotonic() - t0[0])
""")
    stdout, stderr = child.communicate(timeout=120)
    assert "KeyboardInterrupt after" in stdout, (stdout, stderr)
    assert float(stdout.split("after")[1]) < 1.0, stdout
    assert (out / "checkpoint.bin").exists() and not (out / "summary.json").exists()


def test_interrupt_main_stops_sweep(tmp_path):
    plan = tmp_path / "plan.toml"
    plan.write_text(SWEEP_PLAN.replace("t_max = 120.0", "t_max = 1e5"))
    out = tmp_path / "sw"
    child = run_python(f"""
import _thread, threading, time, shields
t0 = [None]
def interrupt():
    t0[0] = time.monotonic()
    _thread.interrupt_main()
threading.Timer(1.0, interrupt).start()
try:
    shields.sweep({str(plan)!r}, out={str(out)!r}, jobs=2, quiet=True)
    print("finished")
except KeyboardInterrupt as e:
    print("KeyboardInterrupt after", time.monotonic() - t0[0], e)
""")
    stdout, stderr = child.communicate(timeout=120)
    assert "KeyboardInterrupt after" in stdout and "sweep stopped" in stdout, (stdout, stderr)
    assert float(stdout.split("after")[1].split()[0]) < 30.0, stdout  # the runs checkpoint first
