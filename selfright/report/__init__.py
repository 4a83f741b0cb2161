"""Figures (one function per figure, taking result objects) and ``selfright reproduce``."""
