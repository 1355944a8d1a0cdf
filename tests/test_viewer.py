"""Tests of the viewer's default layout and guide: what a new user sees when opening a recording.

The blueprint is inspected as the object the recorder gives Rerun; the guide and the styles are
read back from recordings (one synthetic, one of a real short run); ``docs/viewer.md`` is checked
against the entity list the guide is made from.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from talon.monitor import STATE_DETACH, STATE_NONE, STATE_SLIP, STATE_STICK, STATE_UNKNOWN
from talon.outputs import read_rrd
from talon.outputs.blueprint import GUIDE_TEXT, STAR_ENTITY, build_blueprint
from talon.outputs.layout import (
    ENTITIES,
    GUIDE_ENTITY,
    MEASURE_ENTITIES,
    PAD_COLOR,
    PAD_SERIES_COLORS,
    STAR_COLOR,
    STATE_COLORS,
    TIMELINE_TIME,
    entity_table_markdown,
)

ROOT = Path(__file__).resolve().parents[1]
VIEWER_PAGE = ROOT / "docs" / "viewer.md"
SCREENSHOT = ROOT / "docs" / "images" / "viewer.png"
SCREENSHOT_MAX_BYTES = 500_000
"""Largest screenshot kept in the repository [bytes]."""
COLOR_SEPARATION = 60.0
"""Smallest Euclidean distance in RGB between two colours that must not be confused [0-255 units]
(60 is about a quarter of the way from a primary to black)."""
SHOWN_STATES = (STATE_STICK, STATE_SLIP, STATE_DETACH, STATE_UNKNOWN, STATE_NONE)
"""Every pad code that colours a force arrow."""
RERUN_OWN = "/__properties"
"""Entities Rerun writes itself (the recording's properties), not the recorder."""


def _views(container) -> list:
    """Every view of a blueprint container, depth first."""
    import rerun.blueprint as rrb

    if isinstance(container, rrb.View):
        return [container]
    return [v for child in container.contents for v in _views(child)]


def _distance(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a[:3], dtype=float) - np.asarray(b[:3], dtype=float)))


def _rgba(packed: int) -> tuple[int, int, int, int]:
    """Rerun's packed 0xRRGGBBAA colour as (r, g, b, a)."""
    return tuple(int(packed) >> shift & 0xFF for shift in (24, 16, 8, 0))


# ------------------------------------------------------------------------------- blueprint
def test_blueprint_opens_on_sim_time_with_the_guide_beside_the_3d_view():
    """The time panel's timeline is sim_time; a text view shows the guide; the 3D view hides
    PGR's optimised forces; the measures share a view; every plot spans the whole run."""
    import rerun.blueprint as rrb

    bp = build_blueprint()
    assert bp.time_panel.timeline == TIMELINE_TIME
    views = _views(bp.root_container)
    texts = [v for v in views if isinstance(v, rrb.TextDocumentView)]
    assert GUIDE_ENTITY in [str(v.origin) for v in texts]
    (space,) = [v for v in views if isinstance(v, rrb.Spatial3DView)]
    hidden = space.visualizer_overrides[STAR_ENTITY]
    assert isinstance(hidden, rrb.EntityBehavior) and "False" in repr(hidden)
    plots = [v for v in views if isinstance(v, rrb.TimeSeriesView)]
    (measures,) = [v for v in plots if str(v.origin) == "/measures"]  # CR, PCR, PGR together
    assert all(path.startswith(f"{measures.origin}/") for path in MEASURE_ENTITIES.values())
    for v in plots:
        ranges = repr(v.properties["VisibleTimeRanges"])
        assert TIMELINE_TIME in ranges and "'start': None" in ranges and "'end': None" in ranges, v.name
        assert "TimeAxis" in v.properties, v.name


def _blueprint_columns(path: Path) -> dict[str, dict[str, list]]:
    """The blueprint store of a recording file: entity -> column -> values (every row)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    (store,) = reader.blueprints()
    out: dict[str, dict[str, list]] = {}
    for chunk in reader.stream(store=store).to_chunks():
        rb = chunk.to_record_batch()
        cols = out.setdefault(chunk.entity_path, {})
        for name in rb.schema.names:
            if ":" in name:  # components (not the row ids and the log_time / blueprint indexes)
                cols.setdefault(name.split(":")[-1], []).extend(rb.column(name).to_pylist())
    return out


def test_blueprint_is_written_into_the_recording(tmp_path):
    """The file carries its default layout: read back, it opens on sim_time and has a text view
    on the guide (the viewer needs nothing else to show it)."""
    from talon.outputs import Recorder

    path = tmp_path / "empty.rrd"
    geometry = [{"body": "block", "name": "block", "type": "box", "size": [0.05, 0.01, 0.06], "pad": None}]
    with Recorder(path, pad_names=("p0", "p1"), geometry=geometry):
        pass
    blueprint = _blueprint_columns(path)
    assert blueprint["/time_panel"]["timeline"] == [[TIMELINE_TIME]]
    views = {
        (cols["class_identifier"][0][0], cols["space_origin"][0][0])
        for cols in blueprint.values()
        if "space_origin" in cols
    }
    assert ("TextDocument", GUIDE_ENTITY) in views and ("3D", "/world") in views, views
    hidden = [
        p for p, cols in blueprint.items() if "visible" in cols and p.endswith(f"overrides{STAR_ENTITY}/visualizers")
    ]
    assert [blueprint[p]["visible"] for p in hidden] == [[[False]]]
    _, static = read_rrd(path)
    assert static[GUIDE_ENTITY]["TextDocument:text"] == [[GUIDE_TEXT]]


# -------------------------------------------------------------------------------- colours
def test_pad_series_colours_are_six_distinct_and_no_state_colour():
    """Six pads, six colours at least COLOR_SEPARATION apart, each that far from every arrow state
    colour; the pads' 3D colour is none of the state colours either."""
    assert len(PAD_SERIES_COLORS) == 6
    for a, b in itertools.combinations(PAD_SERIES_COLORS, 2):
        assert _distance(a, b) >= COLOR_SEPARATION, (a, b)
    for pad, code in itertools.product((*PAD_SERIES_COLORS, PAD_COLOR), SHOWN_STATES):
        assert _distance(pad, STATE_COLORS[code]) >= COLOR_SEPARATION, (pad, code)
    assert _distance(STAR_COLOR, STATE_COLORS[STATE_UNKNOWN]) >= COLOR_SEPARATION  # not the old pale lavender


# ---------------------------------------------------------------------------------- guide
def test_guide_explains_colours_measures_and_every_entity():
    """The guide names every documented entity path, the three measures and the state colours."""
    for e in ENTITIES:
        assert f"`{e.path}`" in GUIDE_TEXT, e.path
    for words in ("CR", "PCR", "PGR", "stick", "slip", "detach", "magenta", "violet", "y*", "hidden"):
        assert words in GUIDE_TEXT, words


def test_docs_page_has_the_entity_table():
    """docs/viewer.md holds the entity table the guide is made from, as generated (between its
    markers), and shows the screenshot, which is small enough to keep in the repository."""
    text = VIEWER_PAGE.read_text(encoding="utf-8")
    found = re.search(r"<!-- entities:start -->\n(.*?)<!-- entities:end -->", text, re.S)
    assert found, "docs/viewer.md: no <!-- entities:start --> ... <!-- entities:end --> block"
    assert found.group(1) == entity_table_markdown(), (
        "docs/viewer.md's entity table is out of date; paste the output of\n"
        "python -c 'from talon.outputs.layout import entity_table_markdown as t; print(t(), end=\"\")'"
    )
    assert "images/viewer.png" in text
    assert SCREENSHOT.is_file() and SCREENSHOT.stat().st_size <= SCREENSHOT_MAX_BYTES


# ----------------------------------------------------------------------- a real recording
@pytest.fixture(scope="module")
def short_run(tmp_path_factory) -> Path:
    """A short run of the paper's scenario with the optimal grip (every entity kind is logged)."""
    from scenarios import get_scenario
    from talon.runner import run_scenario

    path = tmp_path_factory.mktemp("viewer") / "short.rrd"
    run_scenario(
        get_scenario("paper-disturbances"),
        rrd_path=path,
        duration=0.05,
        analysis_period=0.01,
        grip_policy="optimal",
        progress=False,
    )
    return path


@pytest.mark.slow
def test_every_recorded_entity_is_documented_and_every_documented_one_recorded(short_run):
    """Each entity path of a real recording matches one entry of the list the guide and the docs
    show, and each entry matches a path of the recording."""
    temporal, static = read_rrd(short_run)
    paths = {p for p in {*temporal, *static} if not p.startswith(RERUN_OWN)}
    undocumented = sorted(p for p in paths if not any(e.matches(p) for e in ENTITIES))
    assert not undocumented, f"entities missing from talon.outputs.layout.ENTITIES: {undocumented}"
    unrecorded = [e.path for e in ENTITIES if not any(e.matches(p) for p in paths)]
    assert not unrecorded, f"documented but not recorded: {unrecorded}"


@pytest.mark.slow
def test_recording_carries_the_guide_and_the_styles(short_run):
    """The guide is logged static as Markdown; pads are drawn in the pad colour; the per-pad series
    have six distinct colours in the pads' order; PGR's optimised forces in their own colour."""
    _, static = read_rrd(short_run)
    guide = static[GUIDE_ENTITY]
    assert guide["TextDocument:text"] == [[GUIDE_TEXT]]
    assert "markdown" in str(guide["TextDocument:media_type"])
    pads = [p for p in static if re.fullmatch(r"/world/bodies/[^/]+/[^/]+_pad", p)]
    assert len(pads) == 6
    for p in pads:
        assert [_rgba(c) for c in static[p]["Boxes3D:colors"][0]] == [PAD_COLOR]
    for entity, column in (
        ("/contacts/normal_force", "SeriesLines:colors"),
        ("/contacts/distance", "SeriesLines:colors"),
        ("/contacts/pgr_state", "SeriesPoints:colors"),
    ):
        assert [_rgba(c)[:3] for c in static[entity][column][0]] == list(PAD_SERIES_COLORS)
    assert [_rgba(c) for c in static[STAR_ENTITY]["Arrows3D:colors"][0]] == [STAR_COLOR]
