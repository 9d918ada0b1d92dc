"""The records a worker sends every frame survive pickling unchanged, pickled as their constructors' arguments."""

from __future__ import annotations

import pickle

from biped.engines import make_simulation
from biped.params import Params
from biped.telemetry import StepRecord, Tick


def test_ticks_and_steps_come_back_equal_from_their_constructors_arguments() -> None:
    sim = make_simulation(Params(), max_ticks=0, max_steps=1)
    while sim.step_count < 1:
        tick = sim.step()
    step = sim.telemetry.steps[-1]
    for record, kind in ((tick, Tick), (step, StepRecord)):
        again = pickle.loads(pickle.dumps(record))
        assert type(again) is kind and again == record
        constructor, arguments = record.__reduce__()
        assert constructor is kind and constructor(*arguments) == record
