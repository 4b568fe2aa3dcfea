# @package _global_
# hydra-submitit-launcher (pip install 'c3po[slurm]'): one SLURM job per grid job, submitted as
# a job array; `c3po grid` waits for them. An example: copy this file, set the partition and
# account of your cluster and pass the copy's folder with --config-dir, or override the keys on
# the command line (hydra.launcher.partition=gpu). The figures are for one phase-2 run of
# budget=paper (1M frames, about 20 min on one CPU core of this project's benchmark machine).
defaults:
  - override /hydra/launcher: submitit_slurm

hydra:
  launcher:
    partition: null          # e.g. cpu
    account: null
    timeout_min: 120
    cpus_per_task: 2
    mem_gb: 8
    nodes: 1
    tasks_per_node: 1
    array_parallelism: 64    # the most grid jobs running at once
    submitit_folder: ${hydra.sweep.dir}/.submitit/%j
