"""The app's simulation plumbing: worker processes, the real-time loop, a mirror of each simulation. No viser."""
