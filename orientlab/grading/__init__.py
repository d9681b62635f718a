"""Instructor tools: ``orientlab release`` and ``orientlab grade``."""
