"""Launcher configs of ``c3po grid --launcher NAME`` (data only)."""
