"""Replay Terak frame streams (.tfs operation streams, .fb dumps) into frames.

`open_stream` reads either encoding's header and iterates its frames as
numpy arrays (240, 320) of bool, row 0 at the top, True a lit pixel.  The
``pldc terak-replay STREAM -o OUT`` command turns a stream into PNG frames in
a folder or, for ``OUT.mp4``, a 60 fps video in which each frame is held for
its refreshes, as the Terak showed it.  The formats are described in
docs/terak-frame-stream.md; the writer is pointlight_dsl.backends.terak.
"""

from __future__ import annotations

import math
import os
import re
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Iterator

import numpy as np

from ..backends import terak
from ..diagnostics import Diagnostic, SpecError
from ..spec.limits import STREAM_BYTES, open_regular
from ..output import Outputs

if TYPE_CHECKING:
    from ..backends.ffmpeg import EncoderSettings

# A frame shown longer than a minute is an edited stream, not a display.
MAX_REFRESHES = 3600

H, W = terak.SCREEN_HEIGHT_PX, terak.SCREEN_WIDTH_PX


@dataclass(frozen=True)
class Frame:
    index: int
    refreshes: int  # how many 60 Hz refreshes it stays on the screen (0: never seen)
    pixels: np.ndarray  # (240, 320) bool, row 0 at the top


@dataclass(frozen=True)
class StreamInfo:
    path: Path
    encoding: str  # "ops" or "fb"
    frames: int
    frame_rate_hz: float
    block_px: int | None = None  # ops only: the dumps do not record it
    dots: tuple[str, ...] = ()  # ops only
    display: str | None = None  # ops only


def encoding_of(path: Path, encoding: str | None = None) -> str:
    """ops or fb: the given one, or the one the suffix names."""
    if encoding is not None:
        if encoding not in terak.ENCODINGS:
            raise SpecError(f"unknown terak format '{encoding}' (formats: ops, fb)")
        return encoding
    for name, ext in terak.ENCODINGS.items():
        if path.suffix.lower() == ext:
            return name
    raise SpecError(
        Diagnostic(
            "cannot tell the encoding from the suffix: expected .tfs or .fb, or give --format ops|fb",
            file=str(path),
        )
    )


class Stream:
    """A Terak stream opened for replay: ``info``, and its frames when iterated."""

    def __init__(self, path: str | Path, encoding: str | None = None):
        self.path = Path(path)
        self.encoding = encoding_of(self.path, encoding)
        try:
            # open_regular refuses a FIFO (it would hang) and /dev/zero (it never ends).
            self.info = _read_ops_info(self.path) if self.encoding == "ops" else _read_fb_info(self.path)
        except OSError as e:
            raise SpecError(Diagnostic(f"cannot read: {e.strerror or e}", file=str(self.path))) from None

    def __iter__(self) -> Iterator[Frame]:
        if self.encoding == "ops":
            return _replay_ops(self.path, self.info)
        return _replay_fb(self.path, self.info)


def open_stream(path: str | Path, encoding: str | None = None) -> Stream:
    """Open a .tfs or .fb stream (``encoding`` overrides the suffix)."""
    return Stream(path, encoding)


def read_frames(path: str | Path, encoding: str | None = None) -> np.ndarray:
    """Every frame of a stream as one array (frames, 240, 320) of bool."""
    stream = open_stream(path, encoding)
    out = np.zeros((stream.info.frames, H, W), dtype=bool)
    for frame in stream:
        out[frame.index] = frame.pixels
    return out


def unpack_frame(data: bytes) -> np.ndarray:
    """One 9,600-byte dump (240 lines of 20 LE words, bit 0 leftmost) to (240, 320) bool."""
    packed = np.frombuffer(data, dtype=np.uint8).reshape(H, terak.ROW_BYTES)
    return np.unpackbits(packed, axis=1, bitorder="little").astype(bool)


# --------------------------------------------------------------------------
# Framebuffer dumps


def _read_fb_info(path: Path) -> StreamInfo:
    with open_regular(path, "stream", STREAM_BYTES) as f:
        size = os.fstat(f.fileno()).st_size
        head = f.read(terak.FB_HEADER.size)
    if len(head) < terak.FB_HEADER.size or not head.startswith(terak.FB_MAGIC):
        raise SpecError(Diagnostic("not a Terak framebuffer dump (no TERAK-FB header)", file=str(path)))
    magic, version, header_bytes, width, height, frames, frame_bytes, rate = terak.FB_HEADER.unpack(head)
    problems = []
    if version != terak.FB_VERSION:
        problems.append(f"unsupported version {version} (this reader knows {terak.FB_VERSION})")
    if (width, height, frame_bytes) != (W, H, terak.FRAME_BYTES):
        problems.append(f"expected a {W}x{H} screen of {terak.FRAME_BYTES} bytes a frame, "
                        f"found {width}x{height} and {frame_bytes}")
    if header_bytes < terak.FB_HEADER.size:
        problems.append(f"header size {header_bytes} is below {terak.FB_HEADER.size}")
    elif not problems and size != header_bytes + frames * frame_bytes:
        problems.append(f"size {size} bytes, but the header promises {header_bytes} + "
                        f"{frames} x {frame_bytes} = {header_bytes + frames * frame_bytes}")
    if not (math.isfinite(rate) and rate > 0):
        problems.append(f"frame rate {rate} is not a positive number")
    if problems:
        raise SpecError([Diagnostic(p, file=str(path)) for p in problems])
    return StreamInfo(path, "fb", frames, rate)


def _replay_fb(path: Path, info: StreamInfo) -> Iterator[Frame]:
    with open_regular(path, "stream", STREAM_BYTES) as f:
        header_bytes = terak.FB_HEADER.unpack(f.read(terak.FB_HEADER.size))[2]
        f.seek(header_bytes)
        for first in range(0, info.frames, terak.CHUNK_FRAMES):
            stop = min(info.frames, first + terak.CHUNK_FRAMES)
            counts = terak.refresh_counts(info.frame_rate_hz, first, stop).tolist()
            for k, count in enumerate(counts):
                yield Frame(first + k, count, unpack_frame(f.read(terak.FRAME_BYTES)))


# --------------------------------------------------------------------------
# Operation streams


def _lines(path: Path) -> Iterator[tuple[int, list[str]]]:
    with open_regular(path, "stream", STREAM_BYTES) as f:
        for n, raw in enumerate(f, 1):
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                raise SpecError(Diagnostic("not UTF-8 text", file=str(path), line=n)) from None
            yield n, text.rstrip("\n").split(" ")


def _bad(path: Path, line: int, message: str) -> SpecError:
    return SpecError(Diagnostic(message, file=str(path), line=line))


def _header(path: Path, lines: Iterator[tuple[int, list[str]]]) -> tuple[StreamInfo, int]:
    """Parse the header up to ``begin``; also return the line number of ``begin``."""
    n, first = next(lines, (1, [""]))
    if first != [terak.OPS_MAGIC, str(terak.OPS_VERSION)]:
        if first[:1] == [terak.OPS_MAGIC]:
            raise _bad(path, n, f"unsupported version {' '.join(first[1:])!r} (this reader knows {terak.OPS_VERSION})")
        raise _bad(path, n, f"not a Terak operation stream (expected '{terak.OPS_MAGIC} {terak.OPS_VERSION}')")
    fields: dict[str, list[str]] = {}
    dots: dict[int, str] = {}
    for n, words in lines:
        key, rest = words[0], words[1:]
        if key == "begin":
            break
        if key == "dot" and rest and re.fullmatch(r"[0-9]{1,6}", rest[0]):  # ASCII digits: "²".isdigit() is True, int("²") fails
            dots[int(rest[0])] = " ".join(rest[1:])
        elif key == "dot":
            raise _bad(path, n, f"expected 'dot INDEX NAME' with an index of 0 to 999999, got {' '.join(words)[:60]!r}")
        else:
            fields[key] = rest  # unknown keys are for later minor additions: ignored
    else:
        raise _bad(path, n, "the header has no 'begin' line")

    def need(key: str, count: int) -> list[str]:
        if key not in fields or len(fields[key]) != count:
            raise _bad(path, n, f"the header needs '{key}' with {count} value(s)")
        return fields[key]

    try:
        screen = tuple(int(v) for v in need("screen", 2))
        block = tuple(int(v) for v in need("block", 2))
        frames = int(need("frames", 1)[0])
        rate = float(need("frame_rate", 1)[0])
        dot_count = int(need("dots", 1)[0])
    except ValueError as e:
        raise _bad(path, n, f"bad header value: {str(e)[:80]}") from None
    if not 0 <= frames <= 10**9 or not 0 <= dot_count <= 10**6:
        raise _bad(path, n, f"the header's frames ({frames}) or dots ({dot_count}) are out of range")
    if screen != (W, H):
        raise _bad(path, n, f"screen {screen[0]}x{screen[1]}: this reader knows the {W}x{H} Terak screen")
    if need("mode", 1) != ["xor"]:
        raise _bad(path, n, f"drawing mode {fields['mode'][0]!r}: this reader knows 'xor'")
    if block[0] != block[1] or not 1 <= block[0] <= terak.MAX_BLOCK_PX:
        raise _bad(path, n, f"block {block[0]}x{block[1]}: expected a square of 1 to {terak.MAX_BLOCK_PX}")
    if sorted(dots) != list(range(dot_count)):
        raise _bad(path, n, f"the header declares {dot_count} dots but names {len(dots)}")
    display = " ".join(fields["display"]) if "display" in fields else None
    info = StreamInfo(path, "ops", frames, rate, block[0], tuple(dots[d] for d in range(dot_count)), display)
    return info, n


def _read_ops_info(path: Path) -> StreamInfo:
    return _header(path, _lines(path))[0]


def _replay_ops(path: Path, info: StreamInfo) -> Iterator[Frame]:
    lines = _lines(path)
    _header(path, lines)
    b = info.block_px
    screen = np.zeros((H, W), dtype=bool)
    drawn: list[tuple[int, int] | None] = [None] * len(info.dots)
    index, refreshes = -1, 0

    def xor(col: int, row: int) -> None:
        # DRAWBLOCK clipped to the screen, in XOR mode.
        screen[max(row, 0) : max(row + b, 0), max(col, 0) : max(col + b, 0)] ^= True

    for n, words in lines:
        op = words[0]
        if op in ("D", "E"):
            if index < 0:
                raise _bad(path, n, "a block operation before the first frame line")
            try:
                dot, col, row = (int(v) for v in words[1:])
            except ValueError:
                raise _bad(path, n, f"expected '{op} DOT COL ROW', got {' '.join(words)!r}") from None
            if not 0 <= dot < len(drawn):
                raise _bad(path, n, f"dot {dot} is not declared in the header")
            if op == "E":
                if drawn[dot] != (col, row):
                    raise _bad(path, n, f"erases dot {dot} at {col},{row}, but it was drawn at {drawn[dot]}")
                drawn[dot] = None
            else:
                if drawn[dot] is not None:
                    raise _bad(path, n, f"draws dot {dot} again without erasing it")
                drawn[dot] = (col, row)
            xor(col, row)
        elif op == "F" or op == "end":
            if index >= 0:
                yield Frame(index, refreshes, screen.copy())
            if op == "end":
                if index + 1 != info.frames:
                    raise _bad(path, n, f"{index + 1} frames, but the header says {info.frames}")
                return
            try:
                new_index, refreshes = int(words[1]), int(words[2])
            except (ValueError, IndexError):
                raise _bad(path, n, f"expected 'F INDEX REFRESHES', got {' '.join(words)!r}") from None
            if new_index != index + 1:
                raise _bad(path, n, f"frame {new_index} follows frame {index}")
            if not 0 <= refreshes <= MAX_REFRESHES:
                raise _bad(path, n, f"frame {new_index} is shown for {refreshes} refreshes: expected 0 to {MAX_REFRESHES:,} (a minute at 60 Hz)")
            index = new_index
        elif op:
            raise _bad(path, n, f"unknown operation {op!r}")
    raise _bad(path, n if index >= 0 else 1, "the stream ends without an 'end' line (truncated?)")


# --------------------------------------------------------------------------
# Pictures for people: PNG frames, MP4


def png_bytes(pixels: np.ndarray) -> bytes:
    """A one-bit greyscale PNG of a frame (True white); deterministic bytes."""
    height, width = pixels.shape
    rows = np.packbits(pixels, axis=1)  # PNG packs the leftmost pixel in the high bit
    raw = np.concatenate([np.zeros((height, 1), dtype=np.uint8), rows], axis=1).tobytes()

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 1, 0, 0, 0, 0)  # 1 bit, greyscale
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def write_pngs(stream: Stream, folder: Path, scale: int = 1) -> int:
    """frame_000000.png ... in ``folder``, all renamed into place together."""
    with Outputs(folder / "frame_000000.png", follow_links=False) as outputs:
        for frame in stream:
            with outputs.open(folder / f"frame_{frame.index:06d}.png") as f:
                f.write(png_bytes(_scaled(frame.pixels, scale)))
    # Frames of an earlier, longer replay into this folder would mix with ours;
    # an input of this command that happens to carry such a name stays.
    from ..output import gate_inputs

    inputs = gate_inputs()
    for old in folder.glob("frame_*.png"):
        m = re.fullmatch(r"frame_(\d{6,})\.png", old.name)
        if m and int(m.group(1)) >= stream.info.frames and old.is_file() and not old.is_symlink():
            st = old.stat()
            if (st.st_dev, st.st_ino) not in inputs:
                old.unlink()
    return stream.info.frames


PNG_BYTES = 1200  # a frame of a few hundred dots, one bit a pixel, deflated (an empty one is 89)
MP4_BYTES_PER_PX = 0.015  # the mp4 backend's figure for H.264 at a low CRF


def estimate(stream: Stream, target: Path, scale: int = 1) -> tuple[int, int]:
    """(files, bytes) a replay into ``target`` writes, from the stream's header,
    checked against the output caps before any frame is made."""
    from ..spec.limits import OUTPUT_BYTES, OUTPUT_FILES, human_bytes

    frames = stream.info.frames
    if target.suffix.lower() == ".mp4":
        files, size = 1, int(video_frames(stream.info) * W * H * scale * scale * MP4_BYTES_PER_PX) + 4096
    else:
        files, size = frames, frames * PNG_BYTES * scale * scale
    where = str(target)
    if files > OUTPUT_FILES.value():
        raise SpecError(
            Diagnostic(
                f"{files:,} PNG frames is over the {OUTPUT_FILES.name} cap of {OUTPUT_FILES.value():,}",
                file=where,
                hint=f"replay into FILE.mp4, or lift the cap with --max-output-files or {OUTPUT_FILES.env}=N",
            )
        )
    if size > OUTPUT_BYTES.value():
        raise SpecError(
            Diagnostic(
                f"estimated {human_bytes(size)}, over the output cap of {human_bytes(OUTPUT_BYTES.value())}",
                file=where,
                hint=f"lift the cap with --max-output-bytes or {OUTPUT_BYTES.env}=BYTES",
            )
        )
    return files, size


def video_frames(info: StreamInfo) -> int:
    """60 Hz refreshes of a replay: each frame held for REFRESH_HZ / frame rate of them."""
    return info.frames * max(1, math.ceil(terak.REFRESH_HZ / info.frame_rate_hz)) if info.frame_rate_hz > 0 else info.frames


def video_settings(scale: int = 1) -> EncoderSettings:
    """What ffmpeg is told for a replay's video: 60 fps H.264, at ``scale`` times the screen's size."""
    from fractions import Fraction

    from ..backends.mp4 import EncoderSettings

    return EncoderSettings(
        width_px=W * scale,
        height_px=H * scale,
        frame_rate=Fraction(terak.REFRESH_HZ),
        pix_fmt_in="yuv420p",  # drawn in its levels: ffmpeg converts nothing (backends/ffmpeg.py)
        pix_fmt_out="yuv420p",
        codec="libx264",
        preset="veryfast",
        crf=10,  # one-bit pictures: a low CRF keeps the block edges clean at small cost
        container="mp4",
    )


def write_mp4(stream: Stream, target: Path, scale: int = 1) -> int:
    """A 60 fps H.264 video, each frame repeated for its refreshes; returns frames written.

    Encoded by the mp4 backend's `Encoder`: ffmpeg's failures are reported,
    Ctrl-C stops it, and the bytes do not depend on the machine.
    """
    from ..backends.mp4 import Encoder

    settings = video_settings(scale)
    written = 0
    # An edited stream may hold its frames longer than its rate says (up to
    # a minute each): the refreshes are counted against the estimate as written.
    allowed = 2 * video_frames(stream.info) + terak.REFRESH_HZ
    with Outputs(target) as outputs, Encoder(settings, outputs.temp_path(), shown_as=str(target)) as encoder:
        for frame in stream:
            picture = settings.from_grey(_scaled(frame.pixels, scale).astype(np.uint8) * 255)
            if written + frame.refreshes > allowed:
                raise SpecError(
                    Diagnostic(
                        f"frame {frame.index} brings the video to {written + frame.refreshes:,} refreshes, over twice the "
                        f"{video_frames(stream.info):,} that {stream.info.frames:,} frames at {stream.info.frame_rate_hz:g} Hz make: an edited stream",
                        file=str(stream.path),
                    )
                )
            for _ in range(frame.refreshes):
                encoder.write(picture)
                written += 1
    return written


def _scaled(pixels: np.ndarray, scale: int) -> np.ndarray:
    return pixels if scale == 1 else pixels.repeat(scale, axis=0).repeat(scale, axis=1)


# --------------------------------------------------------------------------
# pldc terak-replay


def add_arguments(parser, command: str) -> None:
    """Arguments of ``pldc terak-replay``."""
    parser.description = (
        "Replay a Terak frame stream (.tfs operations or .fb dumps) into PNG frames "
        "(OUT is a folder) or a 60 fps MP4 (OUT ends in .mp4)."
    )
    parser.add_argument("stream", metavar="STREAM", help="a .tfs or .fb file written by --backend terak")
    parser.add_argument("-o", "--output", required=True, metavar="OUT", help="folder for PNG frames, or FILE.mp4")
    parser.add_argument("--format", choices=sorted(terak.ENCODINGS), default=None,
                        help="the stream's encoding, if its suffix does not say")
    parser.add_argument("--size", default=None, metavar="WxH",
                        help=f"frame size in pixels, a whole multiple of the Terak's {W}x{H} (up to 8 times; default {W}x{H})")
    parser.add_argument("--scale", type=int, default=None, metavar="N",
                        help="enlarge each pixel to N x N (1-8, default 1); --size says the same in pixels")
    from ..spec.limits import OUTPUT_FILES, add_output_cap

    add_output_cap(parser)
    parser.add_argument("--max-output-files", type=int, default=None, metavar="N",
                        help=f"refuse more than N PNG frames (default {OUTPUT_FILES.default:,}, or ${OUTPUT_FILES.env})")


def run(args, command: str) -> int:
    """Replay ``args.stream`` into ``args.output``; returns the exit status."""
    scale = _scale_of(args.size, args.scale)
    from ..spec.limits import OUTPUT_FILES, OVERRIDES, apply_output_cap

    apply_output_cap(args)
    if getattr(args, "max_output_files", None) is None:
        OVERRIDES.pop(OUTPUT_FILES.env, None)
    else:
        OVERRIDES[OUTPUT_FILES.env] = args.max_output_files
    stream = open_stream(args.stream, args.format)
    out = Path(args.output)
    estimate(stream, out, scale)
    if out.suffix.lower() == ".mp4":
        write_mp4(stream, out, scale)
    else:
        if out.exists() and not out.is_dir():
            raise SpecError(Diagnostic("exists and is not a folder (PNG frames go into a folder; "
                                       "name it .mp4 for a video)", file=str(out)))
        write_pngs(stream, out, scale)
    return 0


def _scale_of(size: str | None, scale: int | None) -> int:
    """The pixel scale from ``--size WxH`` (a whole multiple of the screen) or ``--scale N``."""
    sizes = ", ".join(f"{W * k}x{H * k}" for k in range(1, 5))
    if size is None:
        scale = 1 if scale is None else scale
        if not 1 <= scale <= 8:
            raise SpecError(Diagnostic(f"--scale must be 1 to 8, got {scale}", file="pldc terak-replay"))
        return scale
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", size)
    k = int(m.group(1)) // W if m else 0
    if not m or not 1 <= k <= 8 or (int(m.group(1)), int(m.group(2))) != (W * k, H * k):
        raise SpecError(Diagnostic(f"--size {size}: the replay is the Terak's {W}x{H} screen enlarged a whole number of times ({sizes}, ... up to {W * 8}x{H * 8})", file="pldc terak-replay"))
    if scale is not None and scale != k:
        raise SpecError(Diagnostic(f"--size {size} is --scale {k}, not --scale {scale}: give one of the two", file="pldc terak-replay"))
    return k
