#!/usr/bin/env python3
"""The library's layers and the includes each may make (docs/model.md, "Layers"): a file under
src/shields/LAYER/ may include headers of LAYER and of the layers LAYERS[LAYER] lists, and
shields/model/error.hpp (the error types every layer throws). Run by the build (CMakeLists.txt,
target check_layers, part of `all`) and by `make test` (style.layers): an include that runs up
the layers fails both, naming the file and line. Exit 1 listing each; 0 when every include is
allowed."""
import pathlib
import re
import sys

# Bottom to top. Each layer may use the ones listed (and itself).
LAYERS = {
    "kernels": [],                                     # pair laws, fluid and drag laws
    "trajectory": [],                                  # file formats, durable writes
    "sqlite": [],                                      # the read-only catalog open
    "model": ["kernels", "trajectory"],                # parameters, the model, the protocol table
    "engine": ["model", "kernels"],                    # the simulation
    "io": ["engine", "model", "kernels", "trajectory"],  # checkpoints, state files
    "run": ["io", "engine", "model", "kernels", "trajectory"],  # the protocols and the run around them
    "analysis": ["model", "sqlite"],                   # tables from catalogs
    "sweep": ["run", "io", "engine", "model", "kernels", "trajectory", "sqlite"],
    "cli": ["sweep", "analysis", "run", "io", "engine", "model", "kernels", "trajectory",
            "sqlite"],
}
ANYWHERE = {"shields/model/error.hpp", "shields/version.hpp"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"(shields/([a-z_]+)/[^"]+)"')


def check(src):
    bad = []
    for layer_dir in sorted((src / "shields").iterdir()):
        if not layer_dir.is_dir():
            continue
        layer = layer_dir.name
        if layer not in LAYERS:
            bad.append(f"{layer_dir}: a directory that is no layer of scripts/check_layers.py")
            continue
        allowed = {layer, *LAYERS[layer]}
        for path in sorted(layer_dir.rglob("*")):
            if path.suffix not in {".cpp", ".hpp"}:
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) not in ANYWHERE and m.group(2) not in allowed:
                    bad.append(f"{path}:{number}: layer {layer} includes {m.group(1)} (layer "
                               f"{m.group(2)}; {layer} may use {', '.join(sorted(allowed))})")
    return bad


def main(argv):
    src = pathlib.Path(argv[1]) if len(argv) > 1 else pathlib.Path(__file__).resolve().parent.parent / "src"
    bad = check(src)
    for line in bad:
        print(line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
