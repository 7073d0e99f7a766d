#!/usr/bin/env python3
"""Sources cite the repository's own docs: every "docs/NAME.md" a file under the given trees names
exists, and none cites MODEL.md, the specification kept outside the repository (docs/model.md
mirrors its sections). Exit 1 listing each offending line."""
import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parent.parent
bad = []
for tree in sys.argv[1:]:
    for path in sorted(pathlib.Path(tree).rglob("*")):
        if path.suffix not in {".cpp", ".hpp", ".py", ".in"} or not path.is_file():
            continue
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if "MODEL.md" in line:
                bad.append(f"{path}:{number}: cites MODEL.md (cite docs/model.md, docs/protocols.md or docs/analysis.md)")
            for doc in re.findall(r"docs/[A-Za-z_]+\.md", line):
                if not (root / doc).exists():
                    bad.append(f"{path}:{number}: cites {doc}, which does not exist")
for line in bad:
    print(line)
sys.exit(1 if bad else 0)
