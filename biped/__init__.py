"""Biped Lab's simulation and control library: the thesis's LIPM-controlled planar biped.

No web code here; only `biped.engines.pymunk` imports pymunk and only
`biped.engines.box2d` imports Box2D.
"""
