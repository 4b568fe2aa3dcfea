# Baxter: the authors' 14-joint vector (both arms, no head); real size.
name: baxter
description: Baxter (two 7-joint arms), phases 1-3 with the paper's settings
robot: baxter
phases: [1, 2, 3]
