# C-3PO: the humanoid droid model designed by this project (no public model exists).
name: c3po
description: C-3PO droid (14 joints), phases 1-3 with the paper's settings
robot: c3po
phases: [1, 2, 3]
