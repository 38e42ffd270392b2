"""Mission recordings: an MCAP file with Foxglove's schemas, chunked and compressed, points kept once a
map cell, read back as a timeline; a file torn at its end loses only its last chunk."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader

from explorer.mission import Mission, MissionConfig
from explorer.recording import MissionRecorder, RecorderParams, RecordingError, read_recording, topics
from explorer.scene import load_scene

FOXGLOVE_TOPICS = {topics.POINTS: "foxglove.PointCloud", topics.POSE: "foxglove.PoseInFrame",
                   topics.TF: "foxglove.FrameTransform", topics.PLAN: "foxglove.SceneUpdate",
                   topics.REGIONS: "foxglove.SceneUpdate",
                   topics.GRAPH_SCENE: "foxglove.SceneUpdate", topics.LOG: "foxglove.Log"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A short real mission on `corridor`, recorded with small chunks (several in one file)."""
    scene = load_scene("corridor")
    mission = Mission(scene, MissionConfig(strategy="semantic", budget_s=40, think_time_s=0.05))
    path = tmp_path_factory.mktemp("rec") / "mission.mcap"
    recorder = MissionRecorder(path, {"scene": "corridor", "strategy": "semantic"}, mission.map.resolution_m,
                               RecorderParams(chunk_bytes=32 * 1024))
    events = []
    for event in mission.run():
        events.append(event)
        recorder.on_event(event, mission)
    recorder.close(mission)
    return path, mission, events


def test_the_file_is_chunked_compressed_mcap_with_foxglove_schemas(recorded):
    path, _, _ = recorded
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        header = reader.get_header()
    assert header.profile == topics.PROFILE
    schemas = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    for topic, name in FOXGLOVE_TOPICS.items():
        assert schemas[topic].name == name and schemas[topic].encoding == "protobuf", topic
    for topic in (topics.EVENTS, topics.DECISIONS, topics.STATUS, topics.GRAPH_JSON):
        assert schemas[topic].encoding == "jsonschema", topic
    assert len(summary.chunk_indexes) >= 3
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    compressed = sum(c.compressed_size for c in summary.chunk_indexes)
    assert compressed < sum(c.uncompressed_size for c in summary.chunk_indexes) / 2


def test_points_are_kept_once_a_map_cell(recorded):
    path, mission, _ = recorded
    recording = read_recording(path)
    res = mission.map.resolution_m
    cells = np.floor(recording.points / res).astype(np.int64)
    assert len(recording.points) > 100
    assert len(np.unique(cells, axis=0)) == len(cells)  # never two points in one cell
    assert float(recording.info["resolution_m"]) == pytest.approx(res)


def test_the_timeline_gives_the_mission_as_it_was(recorded):
    path, mission, events = recorded
    recording = read_recording(path)
    assert not recording.torn
    assert recording.duration_s == pytest.approx(events[-1].time_s)
    assert len(recording.decisions) == sum(e.kind == "decision" for e in events)
    assert recording.end["reason"] == mission.metrics().end_reason
    early, late = recording.frame_at(recording.duration_s / 4), recording.frame_at(recording.duration_s)
    assert len(early.points) < len(late.points) == len(recording.points)
    assert len(early.trajectory) < len(late.trajectory)
    assert np.allclose(late.position, mission.trajectory[-1, 1:], atol=1e-6)
    assert late.coverage_curve[-1][1] == pytest.approx(mission.state.coverage)
    assert early.coverage_curve[-1][0] <= early.time_s
    assert late.graph is not None and {n["id"] for n in late.graph["nodes"] if n["kind"] == "region"} == \
        set(mission.graph.regions)
    kinds = {m["kind"] for m in recording.marks()}
    assert {"decision", "phase", "end"} <= kinds
    times = [m["time_s"] for m in recording.marks()]
    assert times == sorted(times)
    before = recording.frame_at(-5)
    assert before.time_s == 0 and before.decision is None


def _content(recording):
    return (recording.events, recording.decisions, recording.statuses, [g for _, g in recording.graphs],
            recording.points.tobytes(), recording.poses.tobytes())


def test_a_torn_file_loses_only_its_last_chunk(recorded, tmp_path):
    """A crash mid-write: the file ends inside a chunk, with no summary. What it gives back is exactly
    what the file cut at that chunk's start gives (every complete chunk), a prefix of the whole."""
    path, _, _ = recorded
    data = path.read_bytes()
    with path.open("rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 3
    torn_chunk = chunks[len(chunks) // 2]
    at_boundary, mid_chunk = tmp_path / "boundary.mcap", tmp_path / "torn.mcap"
    at_boundary.write_bytes(data[: torn_chunk.chunk_start_offset])
    mid_chunk.write_bytes(data[: torn_chunk.chunk_start_offset + torn_chunk.chunk_length // 2])
    whole, before, torn = read_recording(path), read_recording(at_boundary), read_recording(mid_chunk)
    assert torn.torn and before.torn and not whole.torn
    assert _content(torn) == _content(before)  # only the torn chunk is lost
    assert 0 < len(torn.events) < len(whole.events)
    assert torn.events == whole.events[: len(torn.events)]  # a prefix: what was written before the crash
    assert torn.duration_s < whole.duration_s
    assert _complete_chunks(at_boundary) == chunks.index(torn_chunk)  # every chunk before the torn one


def _complete_chunks(path) -> int:
    count = 0
    with path.open("rb") as f:
        try:
            for record in StreamReader(f, emit_chunks=True).records:
                count += isinstance(record, Chunk)
        except EndOfFile:
            pass
    return count


def test_a_file_that_is_no_recording_is_a_clear_error(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(RecordingError, match="x.mcap: not a mission recording"):
        read_recording(bad)
    with pytest.raises(RecordingError, match="cannot read"):
        read_recording(tmp_path / "missing.mcap")
