# c3po with the paper's configuration, fixed (recipes/_paper.yaml); `c3po reproduce` trains it.
name: c3po-paper
description: C-3PO droid (14 joints) with the paper's settings, fixed for reproduction (c3po reproduce); budget=paper (1M phase-2 frames) unless budget= is given
base: _paper
robot: c3po
