"""Robots: one self-contained folder per robot (MJCF, robot.yaml, reference motions) and the loader."""
