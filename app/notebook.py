"""The lab inside a Jupyter notebook: `lab = show_lab()` starts it in the kernel and shows it inline, live.

The kernel runs the same `App` as `python -m app`: its viser server and real-time loop
run in background threads and its simulations in a worker process, so the cell
returns at once and the notebook stays usable. The page is shown in an iframe on the
kernel's port: JupyterLab and VS Code (a local kernel, or a remote one whose port VS
Code forwards) open it as it is; Colab serves the port through its own proxy
(`google.colab.output.serve_kernel_port_as_iframe`). Needs the `notebook` extra.
"""

from __future__ import annotations

import atexit
import sys

from app.server import App
from biped.extras import require

_display = require("IPython.display", "notebook", "app.notebook")
IFrame, display = _display.IFrame, _display.display


FIRST_PORT = 8080  # the lab's first port to try; viser moves on to the next free one


def start_lab(port: int = FIRST_PORT, workers: int = 1) -> App:
    """A lab in this kernel (one robot per browser tab), stopped when the kernel ends or by its ``stop()``."""
    lab = App(host="127.0.0.1", port=port, workers=workers, teacher_port=None)
    atexit.register(lab.stop)
    return lab


def show_lab(lab: App | None = None, height: int = 720, width: str | int = "100%", port: int = FIRST_PORT) -> App:
    """Show ``lab`` (None: a new one, `start_lab`) in the cell's output, live: sliders, scene and charts; the lab,
    to show again in another cell or to stop."""
    lab = lab or start_lab(port)
    if "google.colab" in sys.modules:  # the browser cannot reach the kernel's 127.0.0.1: Colab proxies the port
        from google.colab import output

        output.serve_kernel_port_as_iframe(lab.port, height=str(height))
    else:
        display(IFrame(lab.url(), width=width, height=height))
    return lab
