"""ROS 2 bags as recordings (rosbags, pure Python; .mcap and .db3).

In recording.toml, ``file`` is a bag folder (with its metadata.yaml) or the bag's .mcap or .db3
file, and ``topic`` names the stream; other topics in the bag are ignored::

    [ft]
    file = "lift_bag"
    decoder = "ros2"
    topic = "/ft_sensor/wrench"        # geometry_msgs/msg/WrenchStamped
    [audio]
    file = "tilt_bag/tilt_bag_0.mcap"
    topic = "/audio/audio"             # audio_common_msgs/msg/AudioDataStamped
    info_topic = "/audio/audio_info"   # audio_common_msgs/msg/AudioInfo (default: the bag's only one)

Times are the messages' header stamps (seconds).  Audio is raw PCM as the AudioInfo says
(``sample_format`` S16LE, S32LE, F32LE or U8, interleaved ``channels``, ``coding_format`` wave or
raw); the message types of audio_common_msgs are registered from their .msg definitions, since
they are not in ROS 2's standard set.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RecordingError, first_line
from ..records import WrenchSeries

WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
AUDIO_TYPE = "audio_common_msgs/msg/AudioDataStamped"
INFO_TYPE = "audio_common_msgs/msg/AudioInfo"

#: audio_common_msgs, as in its ROS 2 package
MSG_DEFINITIONS = {
    "audio_common_msgs/msg/AudioData": "uint8[] data\n",
    "audio_common_msgs/msg/AudioDataStamped": "std_msgs/Header header\naudio_common_msgs/AudioData audio\n",
    "audio_common_msgs/msg/AudioInfo": ("uint8 channels\nuint32 sample_rate\nstring sample_format\n"
                                        "uint32 bitrate\nstring coding_format\n"),
}

#: AudioInfo.sample_format -> numpy dtype and full scale
SAMPLE_FORMATS = {"S16LE": ("<i2", 32768.0), "S32LE": ("<i4", 2147483648.0), "F32LE": ("<f4", 1.0),
                  "U8": ("u1", 128.0), "S8": ("i1", 128.0)}


def typestore():
    """ROS 2 Humble's message types plus audio_common_msgs."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {}
    for name, text in MSG_DEFINITIONS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def _open(path: Path):
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise RecordingError(f"{path}: reading ROS 2 bags needs rosbags: pip install rosbags") from None
    if not path.exists():
        raise RecordingError(f"{path}: ROS 2 bag not found")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise RecordingError(f"{path}: not a ROS 2 bag folder (no metadata.yaml)")
    if path.is_file() and path.suffix.lower() not in (".mcap", ".db3"):
        raise RecordingError(f"{path}: not a ROS 2 bag (give the bag folder, or its .mcap or .db3 file)")
    try:
        reader = AnyReader([path], default_typestore=typestore())
        reader.open()
    except Exception as exc:  # rosbags raises its own ReaderError, AnyReaderError, ...
        first = first_line(exc)
        raise RecordingError(f"{path}: cannot read ROS 2 bag ({first})") from None
    return reader


def _connections(reader, path: Path, topic: str, msgtype: str):
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        have = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})) or "none"
        raise RecordingError(f"{path}: no topic {topic!r} in the bag (topics: {have})")
    wrong = [c.msgtype for c in conns if c.msgtype != msgtype]
    if wrong:
        raise RecordingError(f"{path}: topic {topic!r} is {wrong[0]}, not {msgtype}")
    return conns


def _stamp(msg) -> float:
    return float(msg.header.stamp.sec) + float(msg.header.stamp.nanosec) * 1e-9


def _deserialize(reader, path, conns):
    try:
        for conn, _, raw in reader.messages(connections=conns):
            yield reader.deserialize(raw, conn.msgtype)
    except RecordingError:
        raise
    except Exception as exc:
        first = first_line(exc)
        raise RecordingError(f"{path}: damaged message in the bag ({first})") from None


def read_ros2_wrench(path: str | Path, topic: str) -> WrenchSeries:
    """Force (N) and torque (Nm) of the WrenchStamped messages on ``topic``, by header stamp."""
    path = Path(path)
    if not topic:
        raise RecordingError(f"{path}: a ROS 2 F/T stream needs [ft] topic in recording.toml")
    reader = _open(path)
    try:
        conns = _connections(reader, path, topic, WRENCH_TYPE)
        t, f, tq = [], [], []
        for msg in _deserialize(reader, path, conns):
            w = msg.wrench
            t.append(_stamp(msg))
            f.append((w.force.x, w.force.y, w.force.z))
            tq.append((w.torque.x, w.torque.y, w.torque.z))
    finally:
        reader.close()
    if not t:
        raise RecordingError(f"{path}: topic {topic!r} holds no messages")
    t = np.array(t)
    if np.any(np.diff(t) < 0):
        bad = int(np.argmax(np.diff(t) < 0)) + 1
        raise RecordingError(f"{path}: header stamps on {topic!r} go backwards at message {bad + 1}")
    return WrenchSeries(t, np.array(f), np.array(tq), source=str(path))


def read_ros2_audio(path: str | Path, topic: str, info_topic: str | None = None) -> tuple[np.ndarray, float]:
    """(samples (n, channels) in full-scale units, sample rate in Hz) of the AudioDataStamped
    messages on ``topic``, as the bag's AudioInfo describes them."""
    path = Path(path)
    if not topic:
        raise RecordingError(f"{path}: audio from a ROS 2 bag needs [audio] topic in recording.toml")
    reader = _open(path)
    try:
        conns = _connections(reader, path, topic, AUDIO_TYPE)
        if info_topic:
            info_conns = _connections(reader, path, info_topic, INFO_TYPE)
        else:
            info_conns = [c for c in reader.connections if c.msgtype == INFO_TYPE]
            if len({c.topic for c in info_conns}) != 1:
                found = len({c.topic for c in info_conns})
                raise RecordingError(f"{path}: {'no' if not found else found} {INFO_TYPE} topic"
                                     f"{'s' if found > 1 else ''} in the bag; name it with [audio] info_topic")
        infos = list(_deserialize(reader, path, info_conns))
        if not infos:
            raise RecordingError(f"{path}: the AudioInfo topic holds no message")
        info = infos[0]
        chunks = [bytes(np.asarray(m.audio.data, dtype=np.uint8)) for m in _deserialize(reader, path, conns)]
    finally:
        reader.close()
    where = f"{path} ({topic})"
    fmt = str(info.sample_format).upper()
    if fmt not in SAMPLE_FORMATS:
        raise RecordingError(f"{where}: AudioInfo sample_format {info.sample_format!r} is not one of "
                             f"{', '.join(SAMPLE_FORMATS)}")
    if str(info.coding_format).lower() not in ("wave", "raw", "pcm", ""):
        raise RecordingError(f"{where}: AudioInfo coding_format {info.coding_format!r}: only raw PCM "
                             "(wave) audio can be measured")
    channels, rate = int(info.channels), float(info.sample_rate)
    if channels < 1 or rate <= 0:
        raise RecordingError(f"{where}: AudioInfo says {channels} channels at {rate:g} Hz")
    if not chunks:
        raise RecordingError(f"{where}: no audio messages")
    dtype, scale = SAMPLE_FORMATS[fmt]
    frame = np.dtype(dtype).itemsize * channels
    data = b"".join(chunks)
    for i, c in enumerate(chunks):
        if len(c) % frame:
            raise RecordingError(f"{where}: message {i + 1} holds {len(c)} bytes, not a whole number of "
                                 f"{channels}-channel {fmt} frames ({frame} bytes): the AudioInfo "
                                 "disagrees with the data")
    x = np.frombuffer(data, dtype=dtype).astype(float).reshape(-1, channels)
    if fmt == "U8":
        x = x - 128.0
    x = x / scale
    if rate * len(chunks) < 1:
        raise RecordingError(f"{where}: AudioInfo sample rate {rate:g} Hz cannot be right")
    return x, rate


def write_ros2_bag(path: str | Path, wrench: WrenchSeries | None = None, wrench_topic: str = "/ft_sensor/wrench",
                   audio: np.ndarray | None = None, rate_hz: float = 16000.0, audio_topic: str = "/audio/audio",
                   info_topic: str = "/audio/audio_info", t0: float = 0.0, chunk: int = 1024,
                   storage: str = "mcap", info_fields: dict | None = None) -> Path:
    """Write a ROS 2 bag folder at ``path`` (samples and tests): WrenchStamped messages of
    ``wrench`` and S16LE AudioDataStamped messages of ``audio`` (full scale, (n, channels)) in
    chunks of ``chunk`` frames starting at ``t0`` seconds, with one AudioInfo (``info_fields``
    replace its fields: tests of a bag whose AudioInfo disagrees with its data)."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typestore()
    T = store.types
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    Vector3, Wrench = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Wrench"]

    def header(t: float):
        sec = int(np.floor(t))
        return Header(stamp=Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000), frame_id="")

    path = Path(path)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=8, storage_plugin=plugin) as w:
        if wrench is not None:
            conn = w.add_connection(wrench_topic, WRENCH_TYPE, typestore=store)
            for t, f, q in zip(wrench.t, wrench.force, wrench.torque):
                msg = T[WRENCH_TYPE](header=header(float(t)), wrench=Wrench(
                    force=Vector3(x=float(f[0]), y=float(f[1]), z=float(f[2])),
                    torque=Vector3(x=float(q[0]), y=float(q[1]), z=float(q[2]))))
                w.write(conn, int(round(float(t) * 1e9)), store.serialize_cdr(msg, WRENCH_TYPE))
        if audio is not None:
            x = np.asarray(audio, dtype=float)
            x = x[:, None] if x.ndim == 1 else x
            info_conn = w.add_connection(info_topic, INFO_TYPE, typestore=store)
            fields = {"channels": x.shape[1], "sample_rate": int(rate_hz), "sample_format": "S16LE",
                      "bitrate": 0, "coding_format": "wave", **(info_fields or {})}  # tests: a wrong one
            info = T[INFO_TYPE](**fields)
            w.write(info_conn, int(round(t0 * 1e9)), store.serialize_cdr(info, INFO_TYPE))
            conn = w.add_connection(audio_topic, AUDIO_TYPE, typestore=store)
            pcm = np.clip(np.round(x * 32768.0), -32768, 32767).astype("<i2")
            for start in range(0, len(pcm), chunk):
                t = t0 + start / rate_hz
                data = np.frombuffer(pcm[start:start + chunk].tobytes(), dtype=np.uint8)
                msg = T[AUDIO_TYPE](header=header(t), audio=T["audio_common_msgs/msg/AudioData"](data=data))
                w.write(conn, int(round(t * 1e9)), store.serialize_cdr(msg, AUDIO_TYPE))
    return path
