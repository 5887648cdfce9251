"""Figures and animations (matplotlib, imported lazily)."""
