"""The skeleton side of c3po: human motion data from the sensor file to the aligned training set.

Modules (import the one you need; this package imports none of them itself):

- :mod:`c3po.data.skeleton`: the Kinect v2 / NTU 25-joint skeleton, the six classes, the arm
  keypoints and the 20 Hz control step (constants only).
- :mod:`c3po.data.ntu`: the NTU RGB+D ``.skeleton`` reader and writer.
- :mod:`c3po.data.refine`: the refinement rules (paper Sec. III-C) and the train/test split.
- :mod:`c3po.data.align`: the torso frame (paper Eq. 4-5).
- :mod:`c3po.data.prepare`: ``c3po data prepare``: raw folder -> one prepared ``.npz``.
- :mod:`c3po.data.prepared`: the prepared file's format and its reader ``load_prepared``.
- :mod:`c3po.data.default`: the embedded synthetic set, generated once and cached.
- :mod:`c3po.data.synth`: the synthetic NTU-format generator (docs/synthetic.md).
- :mod:`c3po.data.show`: 3-D stick-figure drawings of a recording.
"""
