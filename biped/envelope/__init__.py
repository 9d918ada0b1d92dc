"""Walking envelope: what the robot does at its base law, section by section, each figure next to its target.

Sections (`SECTIONS`): `atlas`, a v_d x T_step x h_c grid on flat ground whose cells the
robot cannot physically do (`reach.limits`) are listed with their reason and not walked;
`rough`, rough ground over profile seeds; `stairs`, over rise and run; `slopes`; `pushes`,
the largest push survived each way (`pushes.largest_push`); `versions`, every robot
version on every engine; `track`, the mean speed at `track.TRACK_SPEEDS`; `real_time`,
`bench.bench`. The walks of all sections go through one `sweep.run_walks` call.
`Grids` holds every grid and step budget (`QUICK`: a few cells of each, for tests);
`envelope` returns one JSON-ready dict, `envelope_html` a self-contained page of it.
"""

from .grids import QUICK, SECTIONS, Grids, parse_sections
from .page import envelope_html
from .runner import envelope, text_table

__all__ = ["QUICK", "SECTIONS", "Grids", "envelope", "envelope_html", "parse_sections", "text_table"]
