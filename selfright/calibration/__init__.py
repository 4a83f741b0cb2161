"""Calibration of a robot preset to the physical robot's observations."""
