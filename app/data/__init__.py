"""The app's data files in one place: the shipped atlases and the help text."""

from pathlib import Path

DATA = Path(__file__).parent


def data_path(name: str) -> Path:
    """The path of the app's data file ``name`` (e.g. ``atlas.csv``)."""
    return DATA / name
