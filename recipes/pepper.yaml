# Pepper trains its own networks and policy (the paper drove Pepper with NAO's policy).
name: pepper
description: Pepper (14 joints, NAO's joint names), phases 1-3 with the paper's settings
robot: pepper
phases: [1, 2, 3]
