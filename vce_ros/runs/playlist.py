"""What ``vce_replay`` plays: a run file's messages as a time-ordered playlist (ROS-free).

``load_playlist(path, topics, namespace)`` reads a run file's command topics (or every topic),
checks that each payload decodes as its type, retargets the recorded namespace and gives the
messages as (t_s from the first, topic, type name, CDR bytes).
"""

from __future__ import annotations

from dataclasses import dataclass

from vce_ros.engine.inputs import check_choice
from vce_ros.runs.command_table import command_of_topic
from vce_ros.runs.runlog import RunFileError, decode_message, message_class, read_messages

MAX_MESSAGES = 1_000_000  # messages a playlist holds (in memory: about 200 bytes each)


@dataclass
class Playlist:
    """Messages to replay: ``items`` of (t_s from the first, topic, type name, CDR bytes)."""

    items: list
    topics: dict  # output topic -> type name
    source_namespace: str

    @property
    def duration_s(self) -> float:
        """Time of the last message (s after the first)."""
        return self.items[-1][0] if self.items else 0.0


def _retarget(topic: str, old_ns: str, new_ns: str) -> str:
    if old_ns and (topic == old_ns or topic.startswith(old_ns + "/")):
        return new_ns + topic[len(old_ns):]
    return topic


def load_playlist(path, topics: str = "commands", namespace: str = "/vce") -> Playlist:
    """Read a run file into a ``Playlist`` (``topics`` is ``commands`` or ``all``).

    The namespace of the recorded command topics becomes ``namespace``. Every message to
    replay must decode as its type (a subscriber would fail on it otherwise): RunFileError
    (an InputError) if one does not, or when the file has nothing to replay.
    """
    check_choice("--topics", topics, ("commands", "all"))
    new_ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    raw = []
    old_ns = None
    for schema, channel, message in read_messages(path):
        is_cmd = command_of_topic(channel.topic) is not None
        if is_cmd and old_ns is None:
            old_ns = channel.topic.rpartition("/cmd/")[0]
        if topics == "commands" and not is_cmd:
            continue
        if schema is None or channel.message_encoding != "cdr":
            continue
        where = f"{path}: {channel.topic} at log time {message.log_time} ns"
        decode_message(message.data, message_class(schema.name, where), where)
        if len(raw) >= MAX_MESSAGES:
            raise RunFileError(f"{path}: more than {MAX_MESSAGES} messages to replay; allowed "
                               "at most that many (--topics commands, or a recording split by "
                               "record_max_duration_s)")
        raw.append((message.log_time, channel.topic, schema.name, message.data))
    if not raw:
        raise RunFileError(f"{path}: no {'command ' if topics == 'commands' else ''}messages "
                         "to replay")
    raw.sort(key=lambda r: r[0])
    t0 = raw[0][0]
    old_ns = old_ns or ""
    items = [((t - t0) * 1e-9, _retarget(topic, old_ns, new_ns), type_name, data)
             for t, topic, type_name, data in raw]
    return Playlist(items, {topic: type_name for _, topic, type_name, _ in items}, old_ns)
