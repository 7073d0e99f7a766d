"""scripts/check_layers.py: the library's includes follow its layers, and an include that runs up
them is caught (the build runs the same check)."""
import os
import subprocess
import sys

SOURCE = os.environ.get("SHIELDS_SOURCE_DIR",
                        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(SOURCE, "scripts", "check_layers.py")


def run(src):
    return subprocess.run([sys.executable, SCRIPT, str(src)], capture_output=True, text=True)


def test_the_library_follows_its_layers():
    p = run(os.path.join(SOURCE, "src"))
    assert p.returncode == 0, p.stdout


def test_an_include_up_the_layers_is_named(tmp_path):
    (tmp_path / "shields" / "model").mkdir(parents=True)
    (tmp_path / "shields" / "run").mkdir()
    (tmp_path / "shields" / "model" / "params.cpp").write_text(
        '#include "shields/base/error.hpp"\n#include "shields/kernels/fluid.hpp"\n'
        '#include "shields/run/registry.hpp"\n')
    (tmp_path / "shields" / "run" / "run.cpp").write_text('#include "shields/model/model.hpp"\n')
    p = run(tmp_path)
    assert p.returncode == 1
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 1, lines
    assert "params.cpp:3: layer model includes shields/run/registry.hpp" in lines[0]


def test_an_unknown_directory_is_refused(tmp_path):
    (tmp_path / "shields" / "gpu").mkdir(parents=True)
    p = run(tmp_path)
    assert p.returncode == 1 and "no layer" in p.stdout


def test_the_builds_layers_against_the_table(tmp_path):
    """--cmake: the include trees the build gives each layer (CMakeLists.txt writes
    build/layers/layers.txt) are the table's; one that differs is named."""
    sys.path.insert(0, os.path.dirname(SCRIPT))
    import check_layers
    lines = [f"{layer}: {';'.join(sorted(check_layers.visible(layer)))}" for layer in check_layers.LAYERS]
    good = tmp_path / "layers.txt"
    good.write_text("\n".join(lines) + "\n")
    p = subprocess.run([sys.executable, SCRIPT, "--cmake", str(good)], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout
    bad = tmp_path / "bad.txt"
    bad.write_text("\n".join(l + ";run" if l.startswith("engine:") else l for l in lines) + "\n")
    p = subprocess.run([sys.executable, SCRIPT, "--cmake", str(bad)], capture_output=True, text=True)
    assert p.returncode == 1 and "layer engine: the build lets it see" in p.stdout, p.stdout
