"""Deployment: a recording to a joint trajectory (:mod:`~c3po.deploy.retarget`), a live stream
(:mod:`~c3po.deploy.stream`), ONNX export (:mod:`~c3po.deploy.export`) and videos
(:mod:`~c3po.deploy.video`). It reads policies through :mod:`c3po.policies` and never imports
a phase runner."""
