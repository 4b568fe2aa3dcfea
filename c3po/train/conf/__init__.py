"""Hydra configs of ``c3po grid`` (grid.yaml) and its launchers (launcher/*.yaml): data only."""
