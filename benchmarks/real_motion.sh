#!/usr/bin/env bash
# The real-motion test sets and the figures of docs/data.md, "Retargeting real motion".
#
#   benchmarks/real_motion.sh build [OUT]              the prepared sets (a minute)
#   benchmarks/real_motion.sh eval [OUT] [ROBOT ...]   c3po compare on each set (tens of minutes)
#   benchmarks/real_motion.sh table [OUT]              the Markdown table of docs/data.md
#   benchmarks/real_motion.sh categories [OUT] [RESULT] one result per category (docs/data.md)
#   benchmarks/real_motion.sh heldout [OUT] [ACTOR]    the held-out validation mix (below)
#
# OUT defaults to runs/real-motion. Eight prepared files, two conditions of four sets:
#   hdm05_subjects_{kinect,clean}.npz    HDM05's nine training classes, actor tr held out
#   hdm05_categories_{kinect,clean}.npz  HDM05's two held-out classes (arm rotations, throws),
#                                        every actor; evaluation only
#   cmu_dance_{kinect,clean}.npz         CMU salsa, martial arts, Indian dance; evaluation only
#   hdm05_val_{kinect,clean}.npz         validation: the training classes of bd, bk, dg (train)
#                                        and mm (test); tr left out
#   workspace_{kinect,clean}.npz         the arm-workspace source (c3po data workspace), four
#                                        performers held out as in the training mix
# heldout (after build): OUT/heldout/mix.npz, the default training mix without actor mm and without two of the
# training classes (VAL_CATEGORIES), and categories_{kinect,clean}.npz, those two classes of every
# actor but tr: a run trained on that mix (c3po train ROBOT data=OUT/heldout/mix.npz
# phases=[1,2]) has never seen mm nor those motions, so `benchmarks/generalisation.py
# --validation --held-out` scores it as the test sets score a shipped run (docs/results.md,
# "A held-out validation actor"). ACTOR (bd, bk, dg or mm, the default) holds out another of
# the four training actors: OUT/heldout_ACTOR/, with actor_{kinect,clean}.npz (that actor's
# motion of the training classes; for mm, hdm05_val's) scored by `--held-out ACTOR`. Each folder
# also gets mix_cmu.npz: its mix with the CMU subjects, as data=synthetic+hdm05+cmu adds them.
# kinect: the clips through the virtual Kinect (three cameras, c3po data kinect); clean: the
# mocap's own joints. Every figure is the reached pose against the clean motion.
set -euo pipefail
cd "$(dirname "$0")/.."
action="${1:-build}"
out="${2:-runs/real-motion}"
# the classes, the held-out actor and the noise threshold of the default training mix
# (c3po/data/default.py), so that these test sets are the mix's test split
read -r HELD TRAIN NOISE <<< "$(python -c 'from c3po.data import default as d
print(",".join(d.HDM05_HELD_OUT_CLASSES), ",".join(d.HDM05_TRAINING_CLASSES),
      f"--noise-threshold={d.HDM05_NOISE_CM:g}")')"
SETS="hdm05_subjects hdm05_categories cmu_dance"

case "$action" in
build)
    mkdir -p "$out"
    [ -f "$out/hdm05_kinect/labels.csv" ] || c3po data kinect hdm05 --out "$out/hdm05_kinect"
    [ -f "$out/cmu_dance_kinect/labels.csv" ] || c3po data kinect cmu_dance --out "$out/cmu_dance_kinect"
    read -r WS_CLIPS WS_HELD <<< "$(python -c 'from c3po.data import default as d
print(d.WORKSPACE_CLIPS, ",".join(d.WORKSPACE_TEST_SUBJECTS))')"
    [ -f "$out/workspace.npz" ] || c3po data workspace --clips "$WS_CLIPS" --out "$out/workspace.npz"
    [ -f "$out/workspace_kinect/labels.csv" ] || \
        c3po data kinect "$out/workspace.npz" --cameras 1 --out "$out/workspace_kinect"
    c3po data prepare --raw "$out/workspace_kinect" --test-subjects "$WS_HELD" \
        --out "$out/workspace_kinect.npz"
    c3po data prepare --raw "$out/workspace.npz" --test-subjects "$WS_HELD" \
        --out "$out/workspace_clean.npz"
    for cond in kinect clean; do
        hdm=hdm05; cmu=cmu_dance
        [ "$cond" = kinect ] && hdm="$out/hdm05_kinect" && cmu="$out/cmu_dance_kinect"
        c3po data prepare --raw "$hdm" --classes "$TRAIN" --test-subjects tr $NOISE \
            --out "$out/hdm05_subjects_$cond.npz"
        c3po data prepare --raw "$hdm" --classes "$HELD" --test-fraction 1 $NOISE \
            --out "$out/hdm05_categories_$cond.npz"
        c3po data prepare --raw "$cmu" --classes all --test-fraction 1 $NOISE \
            --out "$out/cmu_dance_$cond.npz"
        # the validation split recipes are chosen on: actor mm held out of the other three
        c3po data prepare --raw "$hdm" --classes "$TRAIN" --test-subjects mm $NOISE \
            --exclude "$out/hdm05_subjects_$cond.test.txt" --out "$out/hdm05_val_$cond.npz"
    done ;;
eval)
    shift 2 || true
    robots=("$@")
    [ ${#robots[@]} -eq 0 ] && robots=(nao pepper baxter c3po)
    mkdir -p "$out/results"
    for robot in "${robots[@]}"; do
        methods=pretrained,ik  # the closed-form solver exists for NAO and Pepper only
        case "$robot" in nao|pepper) methods=pretrained,analytic,ik ;; esac
        for set in $SETS; do
            for cond in kinect clean; do
                f="$out/results/${robot}_${set}_${cond}.json"
                [ -f "$f" ] && continue
                c3po compare --robot "$robot" --data "$out/${set}_$cond.npz" --frames 12000 \
                    --methods "$methods" --no-contacts --no-progress --json \
                    | tail -n 1 > "$f.tmp" && mv "$f.tmp" "$f"
            done
        done
    done ;;
table)
    python - "$out" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1]) / "results"
rows = {}
order = {name: k for k, name in enumerate(
    ["nao", "pepper", "baxter", "c3po", "g1", "h1", "hdm05_subjects", "hdm05_categories", "cmu_dance"])}
files = sorted(out.glob("*.json"), key=lambda f: [order.get(p, 99) for p in (
    f.stem.split("_", 1)[0], f.stem.split("_", 1)[1].rsplit("_", 1)[0])])
for f in files:
    robot, rest = f.stem.split("_", 1)
    set_, cond = rest.rsplit("_", 1)
    r = json.loads(f.read_text())
    cell = {m: v["reward"]["clean"]["mean"] for m, v in r["methods"].items()}
    rows.setdefault((robot, set_), {})[cond] = (cell, r["frames"])
print("| robot | test set | condition | frames | pretrained policy | analytic | IK |")
print("|---|---|---|---:|---:|---:|---:|")
for (robot, set_), conds in rows.items():
    for cond in ("kinect", "clean"):
        if cond not in conds:
            continue
        cell, frames = conds[cond]
        vals = [cell.get(m) for m in ("pretrained", "analytic", "ik")]
        best = max(v for v in vals if v is not None)
        txt = ["-" if v is None else (f"**{v:.3f}**" if v == best else f"{v:.3f}") for v in vals]
        print(f"| {robot} | {set_} | {cond} | {frames:,} | " + " | ".join(txt) + " |")
PY
    ;;
categories)  # one robot, set and condition per category: benchmarks/real_motion.sh categories OUT nao_hdm05_subjects_clean
    python - "$out" "${3:-nao_hdm05_subjects_clean}" <<'PY'
import json, sys
from pathlib import Path
from c3po.evaluate.report import compare_breakdown
r = json.loads((Path(sys.argv[1]) / "results" / f"{sys.argv[2]}.json").read_text())
print(compare_breakdown(r["methods"]))
PY
    ;;
heldout)
    actor="${3:-mm}"
    VAL_CATEGORIES=depositFloorR,grabHighR
    # the training classes but those two
    read -r SEVEN <<< "$(python - "$VAL_CATEGORIES" <<'PY'
import sys
from c3po.data import default as d
held = sys.argv[1].split(",")
print(",".join(c for c in d.HDM05_TRAINING_CLASSES if c not in held))
PY
)"
    h="$out/heldout"
    [ "$actor" = mm ] || h="$out/heldout_$actor"
    mkdir -p "$h"
    for cond in kinect clean; do
        hdm=hdm05
        [ "$cond" = kinect ] && hdm="$out/hdm05_kinect"
        # tr's clips stay out (its test list names them), the held-out actor's are the test part
        c3po data prepare --raw "$hdm" --classes "$SEVEN" --test-subjects "$actor" $NOISE \
            --exclude "$out/hdm05_subjects_$cond.test.txt" --out "$h/train_$cond.npz"
        c3po data prepare --raw "$hdm" --classes "$VAL_CATEGORIES" --test-fraction 1 $NOISE \
            --exclude "$out/hdm05_subjects_$cond.test.txt" --out "$h/categories_$cond.npz"
        [ "$actor" = mm ] || c3po data prepare --raw "$hdm" --classes "$TRAIN" \
            --test-subjects "$actor" $NOISE --exclude "$out/hdm05_subjects_$cond.test.txt" \
            --out "$h/actor_$cond.npz"
    done
    c3po data merge default "$h/train_kinect.npz" "$h/train_clean.npz" --repeat 1,1,6 \
        --out "$h/mix.npz"
    # the same with the CMU subjects as data=synthetic+hdm05+cmu adds them: mix_cmu.npz
    read -r CMU_HELD CMU_REPEAT <<< "$(python -c 'from c3po.data import default as d
print(",".join(d.CMU_TEST_SUBJECTS), ",".join(map(str, d.CMU_REPEAT)))')"
    [ -f "$out/cmu_subjects_kinect/labels.csv" ] || \
        c3po data kinect cmu_subjects --out "$out/cmu_subjects_kinect"
    for cond in kinect clean; do
        src=cmu_subjects
        [ "$cond" = kinect ] && src="$out/cmu_subjects_kinect"
        c3po data prepare --raw "$src" --classes all --test-subjects "$CMU_HELD" $NOISE \
            --out "$h/cmu_$cond.npz"
    done
    c3po data merge "$h/mix.npz" "$h/cmu_kinect.npz" "$h/cmu_clean.npz" --repeat "1,$CMU_REPEAT" \
        --out "$h/mix_cmu.npz" ;;
*) echo "usage: $0 build|eval|table|categories|heldout [OUT] [ROBOT ...]" >&2; exit 2 ;;
esac
