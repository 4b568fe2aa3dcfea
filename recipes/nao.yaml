# NAO's whole pipeline with the paper's settings (SPEC 5-7 are the schema defaults).
name: nao
description: NAO (14 joints), phase 1 (the pipeline so far) with the paper's settings on the default data
robot: nao
# The whole pipeline available in this version; phases 2 and 3 join the list with their runners.
phases: [1]
