#!/usr/bin/env bash
# Regenerate the figures in docs/img, each by the command its page cites.
#
#   benchmarks/docs_figures.sh [robots] [gif] [fig5] [fig7]     (no argument: all four)
#
# robots: the robot renders (seconds); gif: the retargeting clip of README.md and
# docs/retarget.md (seconds); fig5: Fig. 5 on NAO and on Baxter + C-3PO, quick budget, two
# seeds (hours of CPU); fig7: Fig. 7 on NAO for the default and the paper's recipe, quick budget
# (an hour). Runs are kept under $C3PO_FIGURE_RUNS (default runs/figures) and finished ones are
# reused, so a second call only redraws the figures from them.
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-egl}"
runs="${C3PO_FIGURE_RUNS:-runs/figures}"
img=docs/img
parts=("$@")
[ ${#parts[@]} -eq 0 ] && parts=(robots gif fig5 fig7)

train_once() {  # train_once RECIPE RUN_DIR [key=value ...]: a run, unless it is finished
    local recipe="$1" dir="$2"
    shift 2
    [ -f "$dir/summary.json" ] || c3po train "$recipe" run_dir="$dir" "$@"
}

for part in "${parts[@]}"; do
    case "$part" in
    robots)  # docs/robot_models.md, "Renders"
        python docs/render_robots.py ;;
    gif)  # docs/retarget.md, "Videos"
        tmp="$(mktemp -d)"
        c3po data synth --out "$tmp/raw" --scenes-per-class 1 --seed 0
        c3po retarget "$tmp/raw/S001C001P001R001A023.skeleton" --robot nao --method analytic \
            --out "$tmp/wave.csv" --video "$img/nao_retarget.gif" --video-size 480x270 --video-fps 10
        rm -rf "$tmp" ;;
    fig5)  # docs/results.md, "Reproducing the paper's ablations"
        c3po reproduce fig5 --robot nao --budget quick --seeds 2 --launcher joblib --jobs 2 \
            --out "$runs/fig5-nao"
        cp "$runs/fig5-nao/fig5.png" "$img/fig5_nao_quick.png"
        c3po reproduce fig5 --robot baxter --robot c3po --budget quick --seeds 2 \
            --launcher joblib --jobs 2 --out "$runs/fig5-baxter-c3po"
        cp "$runs/fig5-baxter-c3po/fig5.png" "$img/fig5_baxter_c3po_quick.png" ;;
    fig7)  # docs/phase3.md, "Measured: Fig. 7"
        train_once nao "$runs/nao-s0"
        c3po reproduce fig7 --robot nao --run "$runs/nao-s0" --budget quick --out "$runs/fig7-nao"
        cp "$runs/fig7-nao/fig7.png" "$img/fig7_nao_quick.png"
        train_once nao-paper "$runs/nao-paper-s0" budget=quick
        c3po reproduce fig7 --robot nao --recipe nao-paper --run "$runs/nao-paper-s0" \
            --budget quick --out "$runs/fig7-nao-paper"
        cp "$runs/fig7-nao-paper/fig7.png" "$img/fig7_nao_paper_quick.png" ;;
    *)
        echo "docs_figures.sh: unknown part '$part' (robots, gif, fig5, fig7)" >&2
        exit 2 ;;
    esac
done
