# NAO's whole pipeline with the paper's settings (the schema defaults, c3po/recipe.py).
name: nao
description: NAO (14 joints), phase 1 (the pipeline so far) with the paper's settings on the default data
robot: nao
# The whole pipeline available in this version; phases 2 and 3 join the list with their runners.
phases: [1]
