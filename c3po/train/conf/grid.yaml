# Hydra config of one grid job (c3po.train.grid): a recipe plus key=value overrides, trained into
# <root>/<recipe>/<overrides>-s<seed>. `c3po grid` writes these keys for you; with
# `python -m c3po.train.grid -m` write them yourself, e.g.
#   python -m c3po.train.grid -m recipe=nao-paper +train.ablation=raw_acyclic,filtered_cyclic
# docs/reproduce.md has the details.
defaults:
  - launcher: basic
  # Hydra leaves Python's logging as it is (its default would send every library's INFO
  # records to stdout); each job prints one line of its own, then c3po train's report
  - override hydra/hydra_logging: none
  - override hydra/job_logging: none
  - _self_

recipe: nao          # a recipe name (c3po recipes) or a .yaml path
root: runs/grid      # the grid's folder: run folders, shared phase-1 folders, Hydra's job folders
share_phase1: true   # train phase 1 once per (robot, seed, data, phase-1 settings) and copy it
train: {}            # the recipe overrides of this job (dotted keys): seed, budget, ablation, ...

hydra:
  job:
    chdir: false
  sweep:
    dir: ${root}/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  run:
    dir: ${root}/single/${now:%Y-%m-%d_%H-%M-%S}
