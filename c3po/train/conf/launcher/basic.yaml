# @package _global_
# Hydra's basic launcher: the jobs one after the other, in this process.
defaults:
  - override /hydra/launcher: basic
