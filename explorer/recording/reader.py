"""Reads a mission recording (MCAP, see `topics`) back into a `Recording` the replay scrubs through.

The file is read as a stream of records (mcap's StreamReader), not through its summary: a file a crash
tore (no summary, a chunk cut off) gives every message of its complete chunks and is marked `torn`;
only its last chunk is lost. Protobuf messages (Foxglove's schemas) are decoded with
mcap-protobuf-support, and only for the two topics replay draws from them (points, poses); the JSON
channels with `json`.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from explorer.errors import UserError
from explorer.log import get_logger
from explorer.recording import topics
from explorer.recording.timeline import Recording

log = get_logger(__name__)

_JSON_TOPICS = {topics.EVENTS, topics.DECISIONS, topics.STATUS, topics.GRAPH_JSON}
_PROTO_TOPICS = {topics.POINTS, topics.POSE}


class RecordingError(UserError):
    """The file is no mission recording (not MCAP, or not written by the recorder)."""


def read_recording(path: str | Path) -> Recording:
    """The recording at `path`; RecordingError when it is none. A torn file gives what its complete
    chunks hold (`Recording.torn`)."""
    path = Path(path)
    try:
        stream = path.open("rb")
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read the recording ({exc.strerror or exc})") from None
    builder = _Builder()
    with stream:
        try:
            for record in StreamReader(stream, emit_chunks=False, validate_crcs=True).records:
                builder.take(record)
        # a torn tail: keep what came before it
        except (McapError, EOFError, ValueError, struct.error, zstandard.ZstdError) as exc:
            if not builder.schemas and not builder.info:
                raise RecordingError(f"{path}: not a mission recording (MCAP): {type(exc).__name__}") from None
            builder.torn = True
            log.warning("%s: torn at its end (%s); replaying its complete chunks", path, type(exc).__name__)
    if not builder.info:
        raise RecordingError(f"{path}: not a mission recording (no {topics.METADATA!r} metadata)")
    return builder.build()


class _Builder:
    """Collects the records of one file, in file order (the order they were written)."""

    def __init__(self) -> None:
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.info: dict[str, str] = {}
        self.complete = False
        self.torn = False
        self.json: dict[str, list[tuple[int, Any]]] = {t: [] for t in _JSON_TOPICS}
        self.point_chunks: list[tuple[int, np.ndarray]] = []
        self.poses: list[tuple[int, tuple[float, float, float]]] = []
        self._decoders: dict[int, Any] = {}
        self._factory = DecoderFactory()

    def take(self, record: Any) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Message):
            self._message(record)
        elif isinstance(record, Metadata) and record.name == topics.METADATA:
            self.info = dict(record.metadata)
        elif isinstance(record, DataEnd | Footer):
            self.complete = True

    def _message(self, message: Message) -> None:
        channel = self.channels.get(message.channel_id)
        if channel is None:
            return
        topic = channel.topic
        if topic in _JSON_TOPICS:
            self.json[topic].append((message.log_time, json.loads(message.data)))
        elif topic in _PROTO_TOPICS:
            decoded = self._decoder(channel)(message.data)
            if topic == topics.POINTS:
                points = np.frombuffer(decoded.data, np.float32).reshape(-1, 3)
                self.point_chunks.append((message.log_time, points))
            else:
                p = decoded.pose.position
                self.poses.append((message.log_time, (p.x, p.y, p.z)))

    def _decoder(self, channel: Channel) -> Any:
        decoder = self._decoders.get(channel.id)
        if decoder is None:
            decoder = self._factory.decoder_for(channel.message_encoding, self.schemas.get(channel.schema_id))
            if decoder is None:
                raise RecordingError(f"topic {channel.topic}: no decoder for {channel.message_encoding}")
            self._decoders[channel.id] = decoder
        return decoder

    def build(self) -> Recording:
        start_ns = int(self.info.get("start_ns", "0") or 0)

        def seconds(t_ns: int) -> float:
            return (t_ns - start_ns) / 1e9

        def timed(topic: str) -> list[dict[str, Any]]:
            return [{**value, "time_s": value.get("time_s", seconds(t))} for t, value in self.json[topic]]

        graphs = [(seconds(t), value) for t, value in self.json[topics.GRAPH_JSON]]
        points = [p for _, p in self.point_chunks]
        return Recording(
            info=self.info, events=timed(topics.EVENTS), decisions=timed(topics.DECISIONS),
            statuses=timed(topics.STATUS), graphs=graphs,
            point_times=np.array([seconds(t) for t, _ in self.point_chunks], float),
            point_ends=np.cumsum([len(p) for p in points], dtype=np.int64),
            points=np.concatenate(points) if points else np.zeros((0, 3), np.float32),
            pose_times=np.array([seconds(t) for t, _ in self.poses], float),
            poses=np.array([p for _, p in self.poses], float).reshape(-1, 3),
            torn=self.torn or not self.complete)
