"""Frames go into ffmpeg's pipe without a copy where Linux allows (ffmpeg.send).

ffmpeg then reads a block from pldc's own memory.  The rule that keeps this
safe is the pipe's size: once a block at least as large is all in, nothing
older is left unread.  These tests hold pipes whose reader they control, so
what they check does not depend on who runs first, then run ffmpeg itself.
"""

from __future__ import annotations

import fcntl
import os
import subprocess
import threading
from fractions import Fraction

import numpy as np
import pytest

from pointlight_dsl.backends import ffmpeg

splice = ffmpeg._vmsplice()
needs_vmsplice = pytest.mark.skipif(splice is None, reason="no vmsplice on this system")


def page_aligned(nbytes: int) -> np.ndarray:
    """A buffer starting on a page, so that its pages are exactly nbytes / 4096 pipe slots."""
    raw = np.zeros(nbytes + 8192, dtype=np.uint8)
    start = -raw.ctypes.data % 4096
    return raw[start : start + nbytes]


def small_pipe() -> tuple[int, int, int]:
    r, w = os.pipe()
    fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, 65536)
    return r, w, fcntl.fcntl(w, fcntl.F_GETPIPE_SZ)


@needs_vmsplice
def test_the_kernel_reads_a_spliced_block_from_our_memory():
    # Why the rule is needed: a block's pages are the pipe's until read.
    r, w, size = small_pipe()
    block = page_aligned(size // 2)
    block[:] = 1
    assert splice(w, block.ctypes.data, len(block)) == len(block)  # fits: nothing blocks
    block[:] = 9
    assert set(os.read(r, len(block))) == {9}
    os.close(r), os.close(w)


def test_a_block_smaller_than_the_pipe_is_copied_so_it_is_free_at_once():
    r, w, size = small_pipe()
    block = page_aligned(size // 2)
    block[:] = 1
    assert ffmpeg.send(w, block, splice, size) is False
    block[:] = 9  # nothing has read the pipe yet
    assert set(os.read(r, len(block))) == {1}
    os.close(r), os.close(w)


@needs_vmsplice
def test_a_block_as_large_as_the_pipe_frees_the_one_before_it():
    r, w, size = small_pipe()
    got = bytearray()

    def reader():
        while chunk := os.read(r, 4096):  # a page at a time: the pipe stays full
            got.extend(chunk)

    thread = threading.Thread(target=reader)
    thread.start()
    ring = [page_aligned(size) for _ in range(2)]
    sent = []
    for i in range(8):
        buf = ring[i % 2]
        buf[:] = np.arange(len(buf)) % 251 + i
        sent.append(buf.tobytes())
        assert ffmpeg.send(w, buf, splice, size) is True
        ring[(i + 1) % 2][:] = 255  # the block before this one: free by the rule
    os.close(w)
    thread.join(timeout=60)
    os.close(r)
    assert bytes(got) == b"".join(sent)


def lossless(w: int, h: int) -> ffmpeg.EncoderSettings:
    return ffmpeg.EncoderSettings(w, h, Fraction(60), "gray", "gray", "libx264", "ultrafast", None, "matroska")


def frame(i: int, w: int, h: int) -> np.ndarray:
    """A frame no other frame equals: a ramp shifted by i."""
    return ((np.arange(w)[None, :] + np.arange(h)[:, None] * 3 + 17 * i) % 251).astype(np.uint8)


@needs_vmsplice
def test_ffmpeg_encodes_frames_handed_over_from_a_ring_of_two(tmp_path):
    w, h, n = 1024, 1040, 12  # a frame is a little over ffmpeg's 1 MiB pipe
    ring = [np.empty((1, h, w), dtype=np.uint8) for _ in range(2)]
    with ffmpeg.Encoder(lossless(w, h), tmp_path / "v.mkv") as enc:
        for i in range(n):
            buf = ring[i % 2]
            buf[0] = frame(i, w, h)
            enc.write(buf)
            assert enc._held is buf  # handed over, not copied
            ring[(i + 1) % 2][...] = 255
    cmd = [ffmpeg.ffmpeg_exe(), "-v", "error", "-i", str(tmp_path / "v.mkv"), "-f", "rawvideo", "-pix_fmt", "gray", "-"]
    video = np.frombuffer(subprocess.run(cmd, capture_output=True, check=True).stdout, dtype=np.uint8).reshape(-1, h, w)
    np.testing.assert_array_equal(video, np.stack([frame(i, w, h) for i in range(n)]))
