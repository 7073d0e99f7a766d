#!/usr/bin/env bash
# The main job in small: protocol A (a bed settling at Θ = 0), protocol B (the settled bed driven by a
# rising Shields number until it fails), a mobile bed at fixed Θ, and a picture of the failed bed.
set -euo pipefail
shields=${1:-build/bin/shields}
out=${SHIELDS_DEMO_OUT:-out/demo}
mkdir -p "$out"
echo "demo: protocol A at theta = 0 (settling) -> $out/settle"
"$shields" run examples/settle_A.toml --out "$out/settle" --force
echo "demo: protocol B from the settled bed -> $out/onset"
"$shields" run examples/onset_B.toml --set run.start_from="$out/settle" --out "$out/onset" --force
echo "demo: a mobile bed at fixed theta -> $out/mobile"
"$shields" run examples/fixed.toml --out "$out/mobile" --force
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  /usr/bin/python3 python/render.py "$out/onset/final_state.csv" --color velocity \
    --out "$out/onset/bed.png" >/dev/null && echo "demo: picture of the failed bed: $out/onset/bed.png"
fi
echo "demo: the smoke-scale reproduction (sweeps, analysis, figures) -> $out/reproduce"
"$shields" reproduce all --scale smoke --out "$out/reproduce"
echo
echo "demo results:"
for d in settle onset mobile; do
  /usr/bin/python3 - "$out/$d/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
r = s["results"]
extra = ""
if r.get("t_stop") is not None: extra += f" t_stop={r['t_stop']:.3f}"
if r.get("theta_failure") is not None: extra += f" theta_f={r['theta_failure']:.4f} depth={r['failure_depth']:.2f}"
print(f"  {sys.argv[1]}: protocol {s['protocol']}, status {s['status']}, t={s['simulated_time']:.2f}{extra}, "
      f"{s['performance']['particle_steps_per_second']:.3g} particle-steps/s")
PY
done
echo "figures: $out/reproduce/figures/ (PNG and PDF); tables: $out/reproduce/tables/"
echo "files: timeseries.csv, profiles.csv, events.csv (B), final_state.csv, summary.json in each directory (docs/formats.md)"
