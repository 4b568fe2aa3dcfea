# pepper with the paper's configuration, fixed (recipes/_paper.yaml); `c3po reproduce` trains it.
name: pepper-paper
description: Pepper (14 joints, NAO's joint names; the paper drove it with NAO's policy) with the paper's settings, fixed for reproduction (c3po reproduce); budget=paper (1M phase-2 frames) unless budget= is given
base: _paper
robot: pepper
