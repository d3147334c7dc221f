"""Finding the processes a test left behind, by what their command lines say (Linux /proc)."""

from pathlib import Path


def processes_mentioning(text: str) -> list[int]:
    """Pids of the processes whose command line contains ``text`` (an ffmpeg writing into tmp_path)."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            if text in cmdline.read_bytes().decode("utf-8", "replace"):
                found.append(int(cmdline.parent.name))
        except OSError:
            pass  # gone while we looked
    return found
