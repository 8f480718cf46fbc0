"""Output files written safely: a new file unless replacing is asked for, never a symlink's target.

Every file a user names as an output (the plant's ``record``, ``vce_sim run --out/--csv``,
``recover``'s OUT, ``compare --plots``, ``paper``, a study's table and kept run files) is
created by ``open_output`` (or ``output_fd``), which

- refuses an existing file unless ``overwrite`` (the ``--overwrite`` option,
  ``record_overwrite`` parameter) is given;
- never follows a symbolic link at the path, overwrite or not (``O_NOFOLLOW``; an
  existing link is refused, its target left alone);
- refuses anything but a regular file there (a folder, a FIFO, a device);
- creates the file's own folder when that is missing and its parent exists, never a chain
  of missing folders (``output_folder``).

A writer of several files in one folder takes the folder by ``output_dir``: new, empty, or
``overwrite``. Every refusal is an ``InputError`` naming the path and what is allowed,
checked on the opened file itself, so a file put there between a check and the open is
refused as well.
"""
import errno
import os
import stat
from pathlib import Path

from vce_ros.engine.inputs import InputError, shown_path

OVERWRITE_OPTION = "--overwrite"  # what a refusal of an existing file names by default


def output_folder(folder, what):
    """Folder ``folder`` (a Path), created when missing and its parent exists; else InputError.

    Only this one folder is made: a missing parent is refused, so a mistyped path creates
    nothing anywhere else. An existing folder (or a link to one) is taken as it is.
    """
    folder = Path(folder or ".")
    if folder.is_dir():
        return folder
    if folder.exists() or folder.is_symlink():
        raise InputError(f"{what}: {shown_path(folder)} is not a folder")
    parent = folder.parent
    if not parent.is_dir():
        raise InputError(f"{what}: folder {shown_path(parent)} does not exist (only the "
                         "output's own folder is created, not a chain of folders)")
    try:
        folder.mkdir()
    except FileExistsError:
        pass
    except OSError as exc:
        raise InputError(f"{what}: folder {shown_path(folder)} cannot be created: "
                         f"{exc.strerror or exc}") from None
    return folder


def output_dir(folder, what, overwrite=False, option=OVERWRITE_OPTION):
    """Output folder ``folder`` (``output_folder``); one holding files only with ``overwrite``.

    For writers of several files in one folder (``compare --plots``, ``paper``, a study's
    kept run files): the folder is new or empty, or its files may be replaced; each file in
    it is then written by ``open_output(..., overwrite=True)`` (a symbolic link still
    refused).
    """
    folder = output_folder(folder, what)
    if not overwrite and next(folder.iterdir(), None) is not None:
        raise InputError(f"{what}: folder {shown_path(folder)} holds files of an earlier "
                         f"run; give {option} to replace them, or another folder")
    return folder


def output_fd(path, what, overwrite=False, option=OVERWRITE_OPTION, flags=os.O_WRONLY):
    """A file descriptor of a new output file ``path`` (``flags``: its access mode).

    InputError when a file is there and not ``overwrite`` (naming ``option``), when the path
    is a symbolic link or not a regular file, or when it cannot be created.
    """
    path = Path(path)
    output_folder(path.parent, what)
    mode = os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        _refuse_special(path, what)
        fd = os.open(path, flags | mode, 0o666)
    except FileExistsError:
        raise InputError(_exists(path, what, option)) from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InputError(_link(path, what)) from None
        raise InputError(f"{what} {shown_path(path)} cannot be written: "
                         f"{exc.strerror or exc}") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):  # a FIFO or device put there after the check
        os.close(fd)
        raise InputError(f"{what} {shown_path(path)} is not a regular file")
    os.set_blocking(fd, True)
    return fd


def open_output(path, what, overwrite=False, option=OVERWRITE_OPTION, binary=False):
    """``output_fd`` as a file object (text UTF-8, or ``binary``), for ``with``."""
    fd = output_fd(path, what, overwrite, option)
    if binary:
        return os.fdopen(fd, "wb")
    return os.fdopen(fd, "w", encoding="utf-8", newline="")


def check_output(path, what, overwrite=False, option=OVERWRITE_OPTION):
    """InputError now for what ``output_fd`` would refuse at ``path`` (its folder is made).

    For a writer that opens the file later (or several files: a run's split parts).
    """
    path = Path(path)
    output_folder(path.parent, what)
    _refuse_special(path, what)
    if path.exists() and not overwrite:
        raise InputError(_exists(path, what, option))


def _refuse_special(path, what):
    """InputError when ``path`` is a symbolic link or something other than a regular file."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISLNK(st.st_mode):
        raise InputError(_link(path, what))
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{what} {shown_path(path)} is not a regular file")


def _exists(path, what, option):
    return f"{what} {shown_path(path)} exists; give {option} to replace it, or another path"


def _link(path, what):
    return (f"{what} {shown_path(path)} is a symbolic link: not followed; give the path of "
            "a file (a new one, or one to replace)")
