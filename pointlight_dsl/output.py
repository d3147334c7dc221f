"""Atomic outputs: nothing half-written, no earlier output lost.

A backend writes every file through an `Outputs`: each file goes to a
temporary file beside its target, and only when the whole job has succeeded
are they renamed into place.  On any error (or Ctrl-C) the temporaries are
removed and the targets keep whatever they had before.

Targets that are not regular files are written as such files are meant to
be written: a FIFO, a terminal or ``/dev/null`` is opened and written, never
replaced; a symbolic link is followed (the file it names is replaced,
atomically) unless ``follow_links=False`` (builds: a link planted in an
output folder is replaced, not followed out of it).  A target that is one
of the job's inputs (by path, link or hard link) is refused, and so are a
socket and a block device.  A full disk or a file over the size limit is a
SpecError naming the file and the bytes, the temporary file gone.
"""

from __future__ import annotations

import errno
import io
import os
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO, Iterator

from .diagnostics import Diagnostic, SpecError
from .signals import held_back


class Outputs:
    """The files of one compile job.

    ``primary`` is the path the user gave with ``-o``, or None for standard
    output (``-o -``).  Backends that write more than one file (a program and
    its decks, a dump and its sidecar) name the others with `sibling`.
    """

    def __init__(self, primary: Path | None, inputs: tuple = (), follow_links: bool = True):
        self.primary = Path(primary) if primary is not None else None
        self.inputs = tuple(Path(p) for p in inputs)
        self.follow_links = follow_links
        self.expected_bytes: int | None = None  # an estimate, for messages
        self._pending: list[tuple[Path, Path]] = []  # (temporary, target)
        self._special: set[Path] = set()  # targets written in place (FIFO, device)
        self._stdout_buffer: io.BytesIO | None = None

    @property
    def to_stdout(self) -> bool:
        return self.primary is None

    def sibling(self, name: str) -> Path:
        """A path beside the primary output (in the current folder for stdout)."""
        base = self.primary.parent if self.primary is not None else Path(".")
        return base / name

    def temp_path(self, target: Path | None = None) -> Path:
        """A fresh temporary path beside ``target`` that commit() renames onto it.

        For tools that write by file name (ffmpeg).  The suffix is kept so that
        such tools can still tell the format from it.
        """
        target = Path(target) if target is not None else self.primary
        if target is None:
            raise ValueError("this backend cannot write to standard output; give -o FILE")
        target = self._checked(target)
        try:
            # A FIFO's or device's folder (/dev) is no place for our temporary.
            folder = None if target in self._special else target.parent
            if folder is not None:
                folder.mkdir(parents=True, exist_ok=True)
            # Made and recorded in one step: a signal between the two would leave
            # a temporary that discard() does not know of.
            with held_back():
                fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=folder)
                self._pending.append((Path(tmp), target))
        except OSError as e:
            raise SpecError(Diagnostic(f"cannot write here: {e.strerror or e}", file=str(target))) from None
        os.close(fd)
        return Path(tmp)

    @contextmanager
    def open(self, target: Path | None = None) -> Iterator[BinaryIO]:
        """Open ``target`` (default: the primary output) for binary writing."""
        if target is None and self.primary is None:
            self._stdout_buffer = self._stdout_buffer or io.BytesIO()
            yield self._stdout_buffer
            return
        tmp = self.temp_path(target)
        with open(tmp, "wb") as f:
            try:
                yield f
                f.flush()
            except OSError as e:
                raise self._write_error(e, tmp, self._pending[-1][1] if self._pending else target) from None

    def _checked(self, target: Path) -> Path:
        """The path to write for ``target``, after the refusals above."""
        name = str(target)
        try:
            st = os.stat(target) if self.follow_links else os.lstat(target)
        except FileNotFoundError:
            st = None
        except OSError as e:
            raise SpecError(Diagnostic(f"cannot write here: {e.strerror or e}", file=name)) from None
        if st is not None:
            for inp in self.inputs:
                try:
                    if os.path.samefile(inp, target):
                        raise SpecError(Diagnostic("is an input of this command: refusing to overwrite it", file=name, hint="give another output file"))
                except OSError:
                    pass
            if stat.S_ISDIR(st.st_mode):
                raise SpecError(Diagnostic("is a folder: give the output a file name", file=name))
            if stat.S_ISSOCK(st.st_mode) or stat.S_ISBLK(st.st_mode):
                kind = "a socket" if stat.S_ISSOCK(st.st_mode) else "a block device"
                raise SpecError(Diagnostic(f"is {kind}: pldc writes only files, FIFOs and character devices", file=name))
            if stat.S_ISFIFO(st.st_mode) or stat.S_ISCHR(st.st_mode):
                self._special.add(target)
                return target
            if self.follow_links and os.path.islink(target):
                # Replace the file the link names, and keep the link.
                return Path(os.path.realpath(target))
        return target

    def _write_error(self, e: OSError, tmp: Path, target: Path) -> SpecError:
        try:
            done = os.stat(tmp).st_size
        except OSError:
            done = 0
        need = f" of about {self.expected_bytes:,} needed" if self.expected_bytes else ""
        if e.errno == errno.ENOSPC:
            what = f"no space left on the device after {done:,} bytes{need}"
        elif e.errno == errno.EFBIG:
            what = f"file too large for this system or its limits (RLIMIT_FSIZE) after {done:,} bytes{need}"
        elif e.errno == errno.EDQUOT:
            what = f"disk quota exceeded after {done:,} bytes{need}"
        else:
            what = f"cannot write: {e.strerror or e} after {done:,} bytes"
        return SpecError(Diagnostic(f"{what}; the earlier file, if any, is unchanged", file=str(target)))

    def commit(self) -> list[Path]:
        """Rename every temporary onto its target; flush stdout output."""
        written = []
        mode = _default_file_mode()
        try:
            for tmp, target in self._pending:
                if target in self._special:
                    _copy_into(tmp, target)
                    tmp.unlink()
                    written.append(target)
                    continue
                # mkstemp makes private (0600) files; an output should get the
                # mode any new file would, as if written directly.
                os.chmod(tmp, mode)
                os.replace(tmp, target)
                written.append(target)
        except OSError as e:
            self._pending = [p for p in self._pending if p[1] not in written]
            self.discard()
            raise SpecError(Diagnostic(f"cannot write: {e.strerror or e}", file=str(target))) from None
        self._pending.clear()
        if self._stdout_buffer is not None:
            sys.stdout.flush()
            sys.stdout.buffer.write(self._stdout_buffer.getvalue())
            sys.stdout.buffer.flush()
            self._stdout_buffer = None
        return written

    def discard(self) -> None:
        """Remove every temporary; the targets are untouched."""
        for tmp, _ in self._pending:
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
        self._pending.clear()
        self._stdout_buffer = None

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.discard()


def _copy_into(tmp: Path, target: Path) -> None:
    """Write a finished temporary into a FIFO or device, which is opened, never replaced."""
    fd = os.open(target, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))  # no O_CREAT, no O_TRUNC: it exists
    try:
        with open(tmp, "rb") as src, os.fdopen(fd, "wb", closefd=False) as dst:
            shutil.copyfileobj(src, dst, 1 << 20)
    finally:
        os.close(fd)


def _default_file_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask
