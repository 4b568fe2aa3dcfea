# @package _global_
# hydra-joblib-launcher: the jobs in parallel local processes (loky). One job trains with one
# torch thread (phase1.num_threads, phase2.num_threads), so n_jobs = the cores to use.
defaults:
  - override /hydra/launcher: joblib

hydra:
  launcher:
    n_jobs: 2
