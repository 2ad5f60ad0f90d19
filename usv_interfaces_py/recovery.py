"""Rebuild a complete bag from one whose recorder died without ``close()``.

A :class:`~.recording.BagRecorder` killed by SIGKILL (or a crash, or a full disk)
leaves ``<name>.mcap`` without summary or footer -- rosbags' ``AnyReader`` and
``mcap_ros2`` both refuse it -- and a provisional ``metadata.yaml`` with zero
messages. :func:`recover_bag` reads the MCAP data section record by record with
``mcap.stream_reader.StreamReader`` (which does not need the footer) up to the
last complete chunk, writes every message it found into a new MCAP with
``rosbags.rosbag2.Writer`` (the writer the recorder uses: same layout, same
``metadata.yaml``), and swaps the new file in:

1. ``<name>.mcap`` is hard-linked (or, where links fail, copied) to
   ``<name>.mcap.damaged`` -- the original bytes are never destroyed;
2. the rebuilt file replaces ``<name>.mcap`` with one atomic ``os.replace``;
3. ``metadata.yaml`` is replaced the same way: counts per topic, start time,
   duration, each topic's type, RIHS01 hash and offered QoS, the original
   ``custom_data`` (read from the provisional file) with ``usv_bag_state:
   recovered``.

Interrupted between 2 and 3, the bag still has its provisional metadata and
running :func:`recover_bag` again finishes the job. A bag that is already
complete (``metadata.yaml`` without the provisional marker, and an MCAP that
rosbags opens) is left untouched.

Type hashes: the MCAP holds each type's message definition (its schema) but not
its hash; the hash is computed from that definition with rosbags' typestore
(what ``AnyReader`` does), so it equals what the recorder wrote.
"""

from __future__ import annotations

import os
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .errors import BagError
from .recording import BAG_STATE_KEY

__all__ = ['RecoveryReport', 'recover_bag']


@dataclass(frozen=True)
class RecoveryReport:
    """What :func:`recover_bag` found and did.

    Attributes:
        path: The bag directory.
        recovered: True if the bag was rebuilt; False if it was already complete
            (and left untouched).
        counts: Messages per topic in the bag now.
        damaged: Where the original MCAP file was kept (None if untouched).
        bytes_read: Bytes of the original file up to the end of the last
            complete record (the rest was an incomplete record).
        bytes_total: Size of the original file.
        stopped: Why reading stopped: ``'footer'`` (the file was complete),
            ``'no footer'`` (the file ends after a complete record: the usual
            state after a SIGKILL), ``'truncated'`` (it ends inside a record),
            ``'corrupt: ...'``, or ``'complete'`` for a bag left untouched.
    """

    path: Path
    recovered: bool
    counts: dict[str, int] = field(default_factory=dict)
    damaged: Path | None = None
    bytes_read: int = 0
    bytes_total: int = 0
    stopped: str = ''

    @property
    def message_count(self) -> int:
        """Total messages in the bag now."""
        return sum(self.counts.values())


def _bag_files(path: Path) -> tuple[Path, dict[str, Any] | None]:
    if not path.is_dir():
        msg = f'{path} is not a bag directory'
        raise BagError(msg)
    mcaps = sorted(path.glob('*.mcap'))
    if len(mcaps) != 1:
        msg = (f'{path} is not an MCAP bag: expected one *.mcap file, found '
               f'{len(mcaps)}')
        raise BagError(msg)
    meta_path = path / 'metadata.yaml'
    meta = None
    if meta_path.exists():
        try:
            loaded = yaml.safe_load(meta_path.read_text('utf8'))
        except yaml.YAMLError:
            loaded = None
        if isinstance(loaded, dict):
            meta = loaded.get('rosbag2_bagfile_information')
    return mcaps[0], meta if isinstance(meta, dict) else None


def _is_complete(path: Path, meta: dict[str, Any] | None) -> dict[str, int] | None:
    """Per-topic counts if the bag is complete, else None."""
    if meta is None or (meta.get('custom_data') or {}).get(BAG_STATE_KEY) == 'recording':
        return None
    try:
        reader = Reader(path)
        reader.open()
    except (ReaderError, OSError, KeyError, ValueError, TypeError):
        return None
    try:
        return {c.topic: c.msgcount for c in reader.connections}
    finally:
        reader.close()


class _Rewriter:
    """Feeds records read from the damaged file into a rosbags Writer."""

    def __init__(self, writer: Writer) -> None:
        self.writer = writer
        self.schemas: dict[int, Schema] = {}
        self.connections: dict[int, Any] = {}
        self.hashes: dict[str, str] = {}
        self.jazzy = get_typestore(Stores.ROS2_JAZZY)

    def _rihs01(self, schema: Schema) -> str:
        if schema.name not in self.hashes:
            text = schema.data.decode()
            try:
                store = get_typestore(Stores.EMPTY)
                store.register(get_types_from_msg(text, schema.name))
                self.hashes[schema.name] = store.hash_rihs01(schema.name)
            except Exception:  # an unparsable definition: use Jazzy's hash
                self.hashes[schema.name] = self.jazzy.hash_rihs01(schema.name)
        return self.hashes[schema.name]

    def record(self, rec: Any) -> None:
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            if rec.id in self.connections or rec.schema_id not in self.schemas:
                return
            schema = self.schemas[rec.schema_id]
            qos_text = rec.metadata.get('offered_qos_profiles', '')
            self.connections[rec.id] = self.writer.add_connection(
                rec.topic, schema.name,
                msgdef=schema.data.decode(), rihs01=self._rihs01(schema),
                serialization_format=rec.message_encoding,
                offered_qos_profiles=parse_qos(qos_text) if qos_text else [],
            )
        elif isinstance(rec, Message):
            conn = self.connections.get(rec.channel_id)
            if conn is not None:
                self.writer.write(conn, rec.log_time, rec.data)


def _copy_records(src: Path, rewriter: _Rewriter) -> tuple[int, str]:
    """Stream every complete record of ``src`` into ``rewriter``; (bytes read, why stopped)."""
    good_end = 0
    size = src.stat().st_size
    with src.open('rb') as f:
        reader = StreamReader(f, emit_chunks=True, validate_crcs=False)
        records = iter(reader.records)
        while True:
            try:
                rec = next(records)
                # A chunk is used only once it has been read whole and decodes.
                inner = breakup_chunk(rec, validate_crc=True) if isinstance(rec, Chunk) \
                    else [rec]
            except (StopIteration, EndOfFile):
                return good_end, 'no footer' if 0 < good_end == size else 'truncated'
            except McapError as exc:  # bad magic, CRC mismatch, oversized record, ...
                return good_end, f'corrupt: {exc}'
            except (struct.error, ValueError, UnicodeDecodeError, MemoryError) as exc:
                return good_end, f'corrupt: {exc!r}'
            try:
                for r in inner:
                    rewriter.record(r)
            except (struct.error, ValueError, UnicodeDecodeError, KeyError) as exc:
                # a record that parsed but does not decode (flipped bytes in a schema or a
                # channel outside any CRC-checked chunk): the damage starts here
                return good_end, f'corrupt: a record after byte {good_end} does not decode ' \
                    f'({type(exc).__name__})'
            good_end = f.tell()
            if isinstance(rec, Footer):
                return good_end, 'footer'


def _free_name(path: Path) -> Path:
    if not path.exists():
        return path
    k = 1
    while path.with_name(f'{path.name}.{k}').exists():
        k += 1
    return path.with_name(f'{path.name}.{k}')


def recover_bag(path: str | Path) -> RecoveryReport:
    """Make the bag at ``path`` readable again from what is on disk (see the module docstring).

    Returns:
        A :class:`RecoveryReport`; ``recovered`` is False for a bag that was
        already complete (nothing was changed).

    Raises:
        BagError: ``path`` is not a bag directory with one ``*.mcap`` file, or
            the file is not MCAP at all.
    """
    path = Path(path)
    mcap_path, meta = _bag_files(path)
    total = mcap_path.stat().st_size
    counts = _is_complete(path, meta)
    if counts is not None:
        return RecoveryReport(path, recovered=False, counts=counts, bytes_read=total,
                              bytes_total=total, stopped='complete')
    with mcap_path.open('rb') as f:
        magic = f.read(8)
    if not b'\x89MCAP0\r\n'.startswith(magic[:8]):  # an empty or cut header is truncation
        msg = f'{mcap_path} is not an MCAP file'
        raise BagError(msg)

    work = path / f'.{mcap_path.stem}.recovering'
    if work.exists():
        shutil.rmtree(work)
    work.mkdir()
    try:
        # rosbags names the file after its directory: <work>/<stem>/<stem>.mcap
        writer = Writer(work / mcap_path.stem, version=9, storage_plugin=StoragePlugin.MCAP)
        custom = {str(k): str(v) for k, v in ((meta or {}).get('custom_data') or {}).items()}
        custom[BAG_STATE_KEY] = 'recovered'
        for key, value in custom.items():
            writer.set_custom_data(key, value)
        writer.open()
        rewriter = _Rewriter(writer)
        good_end, stopped = _copy_records(mcap_path, rewriter)
        writer.close()
        new_dir = work / mcap_path.stem
        rebuilt = new_dir / mcap_path.name
        assert rebuilt.exists(), rebuilt

        damaged = _free_name(mcap_path.with_name(mcap_path.name + '.damaged'))
        try:
            os.link(mcap_path, damaged)
        except OSError:
            shutil.copy2(mcap_path, damaged)
        os.replace(rebuilt, mcap_path)
        os.replace(new_dir / 'metadata.yaml', path / 'metadata.yaml')
    finally:
        shutil.rmtree(work, ignore_errors=True)
    counts = {c.topic: writer.counts[c.id] for c in writer.connections}
    return RecoveryReport(path, recovered=True, counts=counts, damaged=damaged,
                          bytes_read=good_end, bytes_total=total, stopped=stopped)
