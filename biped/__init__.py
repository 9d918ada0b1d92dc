"""Biped Lab's simulation and control library: the thesis's LIPM-controlled planar biped.

No web code here; only `biped.simulation` imports the physics engine.
"""
