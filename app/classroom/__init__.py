"""The classroom: students joining with a scenario link, lessons, the ghost and the teacher's page."""
