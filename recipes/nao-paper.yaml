# nao with the paper's configuration, fixed (recipes/_paper.yaml); `c3po reproduce` trains it.
name: nao-paper
description: NAO (14 joints) with the paper's settings, fixed for reproduction (c3po reproduce); budget=paper (1M phase-2 frames) unless budget= is given
base: _paper
robot: nao
