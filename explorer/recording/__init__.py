"""Mission recordings: one MCAP file a mission, with Foxglove's schemas, written as the mission flies
(`MissionRecorder`) and read back as a timeline the console replays (`read_recording`, `Recording`,
`Frame`). The channels are listed in `topics`."""

from explorer.recording.reader import RecordingError, read_recording
from explorer.recording.timeline import Frame, Recording
from explorer.recording.view import light_view, region_label, region_state
from explorer.recording.writer import MissionRecorder, RecorderParams, status_of

RECORDING_NAME = "mission.mcap"

__all__ = ["RECORDING_NAME", "Frame", "MissionRecorder", "RecorderParams", "Recording", "RecordingError",
           "light_view", "read_recording", "region_label", "region_state", "status_of"]
