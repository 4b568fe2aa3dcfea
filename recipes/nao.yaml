# NAO's whole pipeline with the paper's settings (the schema defaults, c3po/recipe.py).
name: nao
description: NAO (14 joints), phases 1 and 2 with the paper's settings; 200k phase-2 frames (budget=paper for the paper's 1M)
robot: nao
# The whole pipeline available in this version (phase 3 joins the list with its runner).
phases: [1, 2]
# A few minutes on a 2-core CPU; budget=paper trains the paper's 1M phase-2 frames.
budget: quick
