#!/usr/bin/env bash
# Leave one actor out: a recipe change validated on each of HDM05's four training actors in turn
# (docs/results.md, "A held-out validation actor").
#
#   benchmarks/folds.sh ROBOT NAME [OVERRIDE ...]
#
# For each actor A of mm, bd, bk and dg: `c3po train ROBOT data=SETS/heldout_A/MIX.npz
# phases=[1,2] run_dir=RUNS/NAME_A OVERRIDE ...` (a finished run is kept), then
# `benchmarks/generalisation.py --validation --held-out A`, which scores the run on actor A (never
# trained on), the workspace set and the two held-out categories, kinect and clean. Prints each
# fold's mean6 and their mean, the figure a change is taken on.
#
# Environment: SETS (runs/real-motion: `benchmarks/real_motion.sh build` and `heldout SETS A` for
# each actor), MIX (mix, or mix_cmu: the held-out mix with the CMU subjects), RUNS (runs/folds),
# OUT (the score cache, runs/folds/scores), JOBS (folds trained at once, 1).
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { echo "usage: $0 ROBOT NAME [OVERRIDE ...]" >&2; exit 2; }
robot="$1"; name="$2"; shift 2
sets="${SETS:-runs/real-motion}"; mix="${MIX:-mix}"; runs="${RUNS:-runs/folds}"
out="${OUT:-$runs/scores}"; jobs="${JOBS:-1}"
mkdir -p "$runs" "$out"

fold() {  # fold ACTOR OVERRIDE...: train and score one fold, its table in RUNS/NAME_ACTOR.md
    set -euo pipefail
    local actor="$1"; shift
    local folder="$sets/heldout_$actor"
    [ "$actor" = mm ] && folder="$sets/heldout"
    if [ ! -f "$folder/$mix.npz" ]; then
        echo "$folder/$mix.npz: missing (benchmarks/real_motion.sh heldout $sets $actor)" >&2
        return 1
    fi
    local run="$runs/${name}_$actor"
    [ -f "$run/phase2.pt" ] || c3po train "$robot" "data=$folder/$mix.npz" "phases=[1,2]" \
        "run_dir=$run" resume=true "$@" > "$run.log" 2>&1
    python benchmarks/generalisation.py --robot "$robot" --validation --held-out "$actor" \
        --run "${name}_$actor=$run" --out "$out" > "$run.md"
}
export -f fold
export robot name sets mix runs out

printf '%s\n' mm bd bk dg | xargs -P "$jobs" -I{} bash -c 'fold "$@"' _ {} "$@"
python - "$runs" "$name" <<'PY'
import re, sys
from pathlib import Path
runs, name = Path(sys.argv[1]), sys.argv[2]
values = {}
for actor in ("mm", "bd", "bk", "dg"):
    text = (runs / f"{name}_{actor}.md").read_text()
    values[actor] = float(re.search(r"real-motion rows, reached ([0-9.]+)", text).group(1))
print(" ".join(f"{a} {v:.4f}" for a, v in values.items()))
print(f"{name}: mean6 over the four held-out actors {sum(values.values()) / len(values):.4f}")
PY
