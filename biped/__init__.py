"""Biped Lab's simulation and control library: the thesis's LIPM-controlled planar biped.

No web code here; only `biped.simulation` imports pymunk and only
`biped.simulation_box2d` imports Box2D.
"""
