# NAO's whole pipeline with the paper's settings (SPEC 5-7 are the schema defaults).
name: nao
description: NAO (14 joints), phases 1-3 with the paper's settings on the default data
robot: nao
phases: [1, 2, 3]
