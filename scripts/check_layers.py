#!/usr/bin/env python3
"""The library's layers and the includes each may make (docs/model.md, "Layers"): a file under
src/shields/LAYER/ may include headers of LAYER and of every layer below it (the layers
LAYERS[LAYER] lists and, transitively, those they use), and shields/version.hpp (generated). The
build gives each layer an include tree of exactly those layers (CMakeLists.txt, shields_layer), so
the compiler refuses what this refuses; this names the file and line. Run by the build (target
check_layers, part of `all`) and by `make test` (style.layers): exit 1 listing each include that
runs up the layers; 0 when every include is allowed.

    check_layers.py [SRC]                      the includes under SRC/shields
    check_layers.py --cmake BUILD/layers/layers.txt
        the layers the build gives each layer (one line "layer: a;b;c") against LAYERS
        (style.layers_agree): exit 1 naming each layer where they differ."""
import pathlib
import re
import sys

# Bottom to top. Each layer may use the ones listed (and itself), and what those use.
LAYERS = {
    "base": [],                                        # error types, input files, durable writes
    "kernels": [],                                     # pair laws, fluid and drag laws
    "trajectory": ["base"],                            # file formats
    "sqlite": ["base"],                                # the read-only catalog open
    "model": ["kernels", "base"],                      # parameters, the model, the protocol table
    "engine": ["model", "kernels"],                    # the simulation
    "io": ["engine", "model", "kernels", "trajectory"],  # checkpoints, state files
    "run": ["io", "engine", "model", "kernels", "trajectory"],  # the protocols and the run around them
    "analysis": ["model", "sqlite"],                   # tables from catalogs
    "sweep": ["run", "io", "engine", "model", "kernels", "trajectory", "sqlite"],
    "cli": ["sweep", "analysis", "run", "io", "engine", "model", "kernels", "trajectory",
            "sqlite"],
}
ANYWHERE = {"shields/version.hpp"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"(shields/([a-z_]+)/[^"]+)"')


def visible(layer):
    """LAYER and every layer below it, transitively."""
    seen, todo = set(), [layer]
    while todo:
        lower = todo.pop()
        if lower not in seen:
            seen.add(lower)
            todo.extend(LAYERS[lower])
    return seen


def check(src):
    bad = []
    for layer_dir in sorted((src / "shields").iterdir()):
        if not layer_dir.is_dir():
            continue
        layer = layer_dir.name
        if layer not in LAYERS:
            bad.append(f"{layer_dir}: a directory that is no layer of scripts/check_layers.py")
            continue
        allowed = visible(layer)
        for path in sorted(layer_dir.rglob("*")):
            if path.suffix not in {".cpp", ".hpp"}:
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) not in ANYWHERE and m.group(2) not in allowed:
                    bad.append(f"{path}:{number}: layer {layer} includes {m.group(1)} (layer "
                               f"{m.group(2)}; {layer} may use {', '.join(sorted(allowed))})")
    return bad


def check_cmake(layers_txt):
    """The build's layers (CMakeLists.txt writes BUILD/layers/layers.txt) against LAYERS."""
    built = {}
    for line in pathlib.Path(layers_txt).read_text().splitlines():
        if line.strip():
            layer, _, seen = line.partition(":")
            built[layer.strip()] = set(filter(None, seen.strip().split(";")))
    bad = []
    for layer in sorted(set(LAYERS) | set(built)):
        if layer not in built:
            bad.append(f"layer {layer} of scripts/check_layers.py is not built (CMakeLists.txt)")
        elif layer not in LAYERS:
            bad.append(f"layer {layer} is built (CMakeLists.txt) but not in scripts/check_layers.py")
        elif built[layer] != visible(layer):
            bad.append(f"layer {layer}: the build lets it see {', '.join(sorted(built[layer]))}; "
                       f"scripts/check_layers.py {', '.join(sorted(visible(layer)))}")
    return bad


def main(argv):
    if len(argv) == 3 and argv[1] == "--cmake":
        bad = check_cmake(argv[2])
    else:
        src = pathlib.Path(argv[1]) if len(argv) > 1 else pathlib.Path(__file__).resolve().parent.parent / "src"
        bad = check(src)
    for line in bad:
        print(line)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
