"""Cache files written whole: a reader sees the old file, the new one, or none, never a part.

The numba runtime's cache file (``jit``) and the design-point memo (``design_memo``) go into
the first of their folders that takes them; a folder that is read-only or full gets nothing,
not a partial file.
"""
import contextlib
import os
import tempfile


def write_whole(folder: str, name: str, data: bytes) -> bool:
    """Write ``data`` as ``folder/name`` through a temporary file there; False if it cannot.

    The file is readable by all (0644, as numba's cache files; a temporary file is 0600), and
    a failure at any step (the folder, the write, the rename) leaves no temporary file behind.
    """
    tmp = None
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, os.path.join(folder, name))
        return True
    except OSError:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return False
