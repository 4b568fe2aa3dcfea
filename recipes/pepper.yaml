# Pepper trains its own networks and policy (the paper drove Pepper with NAO's policy).
name: pepper
description: Pepper (14 joints, NAO's joint names), phase 1 (the pipeline so far) with the paper's settings
robot: pepper
# The whole pipeline available in this version; phases 2 and 3 join the list with their runners.
phases: [1]
