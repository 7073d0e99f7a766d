"""python/render.py's colour range, its clipped count and the profile panel's time (issue: a few
saltating grains made the whole bed one colour; spin was not centred on 0; --frame K showed a
profile of another time without saying so)."""
import importlib.util
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from conftest import SOURCE

_spec = importlib.util.spec_from_file_location("render", os.path.join(SOURCE, "python", "render.py"))
render = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(render)


def frame(**columns):
    n = len(next(iter(columns.values())))
    f = {"x": np.linspace(0.5, 9.5, n), "y": np.full(n, 0.5), "diameter": np.ones(n),
         "vx": np.zeros(n), "phi": np.zeros(n), "width": 10.0, "time": 3.0, "theta": 0.4}
    f.update({k: np.asarray(v, dtype=float) for k, v in columns.items()})
    return f


def test_a_few_fast_grains_do_not_set_the_colour_range():
    vx = np.concatenate([np.linspace(0.0, 0.1, 298), [5.0, 8.0]])  # 2 of 300 saltate
    low, high = render.color_limits([frame(vx=vx)], "velocity")
    assert 0.0 <= low < 0.01 and 0.09 < high < 0.11


def test_few_grains_use_their_whole_range():
    low, high = render.color_limits([frame(vx=[0.0, 0.5, 3.0])], "velocity")
    assert (low, high) == (0.0, 3.0)


def test_spin_is_centred_on_zero():
    omega = np.concatenate([np.linspace(0.0, 1.0, 150), np.linspace(-0.2, 0.0, 50)])
    low, high = render.color_limits([frame(omega=omega)], "spin")
    assert low == -high and 0.9 < high <= 1.0


def test_the_colour_bar_counts_the_grains_beyond_the_range():
    fig, ax = plt.subplots()
    f = frame(vx=[0.0, 0.05, 0.1, 5.0, -1.0])
    _, label, extend = render.draw_bed(ax, f, "velocity", (0.0, 0.1))
    plt.close(fig)
    assert "2 grains beyond the range" in label and extend == "both"
    fig, ax = plt.subplots()
    _, label, extend = render.draw_bed(ax, frame(vx=[0.0, 0.05]), "velocity", (0.0, 0.1))
    plt.close(fig)
    assert "beyond" not in label and extend == "neither"


def test_a_profile_of_another_time_says_which(tmp_path):
    path = tmp_path / "profile.csv"
    path.write_text("# time = 5\ny,fluid_velocity\n0.5,0.1\n1.5,0.8\n")
    profile = render.read_profile(str(path))
    assert profile[2] == 5.0
    fig, ax = plt.subplots()
    render.draw_profile(ax, profile, 2.0, 3.0)
    assert "t = 5" in ax.get_title()
    render.draw_profile(ax, profile, 2.0, 5.0)
    plt.close(fig)
    fig, ax = plt.subplots()
    render.draw_profile(ax, profile, 2.0, 5.0)
    assert ax.get_title() == ""
    plt.close(fig)
