"""Biped Lab's classroom web app on viser, in layers.

`app.sim` (no viser) < `app.page` (one robot's page) < `app.classroom`; the server and entry points on top.
"""
