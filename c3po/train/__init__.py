"""Training: recipes (:mod:`~c3po.train.recipe`), the run and its context
(:mod:`~c3po.train.run`), the three phases (:mod:`~c3po.train.phase1`,
:mod:`~c3po.train.phase2`, :mod:`~c3po.train.phase2_direct`, :mod:`~c3po.train.phase3`),
grids of runs (:mod:`~c3po.train.grid`), the paper's figures (:mod:`~c3po.train.reproduce`) and
the loggers (:mod:`~c3po.train.loggers`). docs/design.md draws where it sits."""
