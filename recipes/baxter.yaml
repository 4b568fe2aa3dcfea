# Baxter: the authors' 14-joint vector (both arms, no head); real size.
name: baxter
description: Baxter (two 7-joint arms), phase 1 (the pipeline so far) with the paper's settings
robot: baxter
# The whole pipeline available in this version; phases 2 and 3 join the list with their runners.
phases: [1]
