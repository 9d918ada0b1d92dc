"""One robot's page: its session (queue and frame cycle), panel, scene, plots, analysis, atlas and recordings."""
