"""YAML recipes composing the phases (package data)."""
