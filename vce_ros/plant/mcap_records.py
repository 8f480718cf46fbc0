"""Crash-tolerant reading of MCAP records (no ROS import; used by the run log and replay).

A file from a killed writer has no summary, no footer and maybe half a chunk at the end;
``records`` yields everything before the cut and then stops silently.
"""
from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from typing import Any

from mcap.exceptions import McapError
from mcap.stream_reader import StreamReader

READ_ERRORS: tuple[type[Exception], ...] = (McapError, struct.error, EOFError, ValueError)
try:  # a dependency of mcap
    import zstandard
    READ_ERRORS += (zstandard.ZstdError,)
except ImportError:  # pragma: no cover
    pass


def records(path: str | os.PathLike, emit_chunks: bool = False) -> Iterator[Any]:
    """Yield the records of an MCAP file in file order, stopping silently at a truncated tail."""
    with open(path, "rb") as f:
        stream = StreamReader(f, emit_chunks=emit_chunks).records
        while True:
            try:
                record = next(stream)
            except StopIteration:
                return
            except READ_ERRORS:
                return
            yield record
