# Pepper trains its own networks and policy (the paper drove Pepper with NAO's policy).
name: pepper
description: Pepper (14 joints, NAO's joint names), phases 1 and 2 with the paper's settings; 200k phase-2 frames (budget=paper for the paper's 1M)
robot: pepper
# The whole pipeline available in this version (phase 3 joins the list with its runner).
phases: [1, 2]
# A few minutes on a 2-core CPU; budget=paper trains the paper's 1M phase-2 frames.
budget: quick
