"""The outputs of a run: the Rerun recording, the JSON lines, and the checks before a run.

Modules (one concept each):

* :mod:`~talon.outputs.paths` — the output paths checked before a run (standard library only);
* :mod:`~talon.outputs.sinks` — :class:`Sink`, an output of a run, and :class:`Sinks`, a run's
  outputs opened and closed together;
* :mod:`~talon.outputs.jsonl` — :class:`JsonlWriter`, one JSON object per analysed step;
* :mod:`~talon.outputs.recorder` — :class:`Recorder`, the Rerun recording;
* :mod:`~talon.outputs.layout` — the recording's timelines, entity paths, scales and colours;
* :mod:`~talon.outputs.blueprint` — what the recording logs once: its layout, shapes and styles;
* :mod:`~talon.outputs.columns` — the recorder's buffers, one array per field;
* :mod:`~talon.outputs.send` — one function per group of entities sending a batch of columns;
* :mod:`~talon.outputs.readback` — :func:`read_rrd`, reading a recording back.

The names below are imported on first use, so that ``talon.outputs.paths`` stays light: the
command line checks its outputs before the slow imports (numpy, numba, Rerun).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .paths import OutputProblem, output_problems

if TYPE_CHECKING:
    from .blueprint import build_blueprint
    from .jsonl import JSON_DIGITS, JSONL_FLUSH_PERIOD, JsonlWriter
    from .layout import FORCE_ARROW_SCALE, MEASURE_ENTITIES, MOMENT_ARROW_SCALE, TIMELINE_STEP, TIMELINE_TIME
    from .readback import read_rrd
    from .recorder import DEFAULT_BATCH, RERUN_LOG_FILTER, Recorder
    from .sinks import Sink, Sinks

_LAZY = {
    "build_blueprint": "blueprint",
    "JSON_DIGITS": "jsonl",
    "JSONL_FLUSH_PERIOD": "jsonl",
    "JsonlWriter": "jsonl",
    "FORCE_ARROW_SCALE": "layout",
    "MEASURE_ENTITIES": "layout",
    "MOMENT_ARROW_SCALE": "layout",
    "TIMELINE_STEP": "layout",
    "TIMELINE_TIME": "layout",
    "read_rrd": "readback",
    "DEFAULT_BATCH": "recorder",
    "RERUN_LOG_FILTER": "recorder",
    "Recorder": "recorder",
    "Sink": "sinks",
    "Sinks": "sinks",
}
"""Public name -> the module of this package that defines it (imported on first use)."""

__all__ = [
    "DEFAULT_BATCH",
    "FORCE_ARROW_SCALE",
    "JSONL_FLUSH_PERIOD",
    "JSON_DIGITS",
    "MEASURE_ENTITIES",
    "MOMENT_ARROW_SCALE",
    "RERUN_LOG_FILTER",
    "TIMELINE_STEP",
    "TIMELINE_TIME",
    "JsonlWriter",
    "OutputProblem",
    "Recorder",
    "Sink",
    "Sinks",
    "build_blueprint",
    "output_problems",
    "read_rrd",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
