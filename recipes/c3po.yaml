# C-3PO: the humanoid droid model designed by this project (no public model exists).
name: c3po
description: C-3PO droid (14 joints), phase 1 (the pipeline so far) with the paper's settings
robot: c3po
# The whole pipeline available in this version; phases 2 and 3 join the list with their runners.
phases: [1]
