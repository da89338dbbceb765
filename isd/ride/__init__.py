"""Ride: the ISO 8608 road input, ISO 2631-1 frequency weighting and the comfort metrics."""
