"""Plumbing every layer may use and that uses no other part of c3po: atomic file writes
(:mod:`~c3po.utils.atomic`), the one-line error type (:mod:`~c3po.utils.errors`), YAML reading
with line numbers (:mod:`~c3po.utils.yamlio`), progress lines (:mod:`~c3po.utils.progress`) and
thread settings (:mod:`~c3po.utils.threads`)."""
