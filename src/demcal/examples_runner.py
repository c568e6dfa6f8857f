"""Placeholder replaced when the engine lands."""
