"""Atomic output that never destroys data: result folders, single files and JSON text.

Every folder optstroke writes carries a marker (``.optstroke-output.json``) listing its
files; ``--force`` replaces only such a folder, and only while it holds nothing else
(docs/outputs.md, "Reliability"). Output paths are checked, and probed for writing, before any work.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from optstroke import interrupt
from optstroke.errors import OutputError, OutputExistsError
from optstroke.version import __version__

FILE_MODE, DIR_MODE = 0o644, 0o755  # temporary files and folders are private until renamed
#: The marker file of every folder optstroke writes: ``{"written_by": "optstroke", "version", "files"}``.
MARKER = ".optstroke-output.json"
#: Names of the files optstroke wrote before its folders carried the marker; a folder without the
#: marker counts as optstroke's when its result.json (or partial.json) is optstroke's and it holds only these.
LEGACY_NAMES = frozenset(
    {
        "result.json",
        "README.md",
        "report.md",
        "report.html",
        "stroke.csv",
        "sweep.csv",
        "sweep.npz",
        "arms.png",
        "loop.png",
        "positions.png",
        "velocity.png",
        "efficiency.png",
        "loops.png",
        "convergence.png",
        "gain.png",
        "orders.png",
        "ratio-maps.png",
        "checkpoint.npz",
        "partial.json",
        "animation.gif",
    }
)
#: GIF comment that marks an animation written by optstroke.
GIF_COMMENT = b"written by optstroke"


def _clean(value: Any) -> Any:
    """JSON-safe copy: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    return value


def to_json(data: dict[str, Any]) -> str:
    """Strict JSON text (no NaN or Infinity)."""
    return json.dumps(_clean(data), indent=2, allow_nan=False)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None


def _entries(folder: Path) -> tuple[set[str], set[str]]:
    """Files (and symbolic links) and sub-folders below ``folder``, as relative POSIX paths."""
    files: set[str] = set()
    dirs: set[str] = set()
    for root, dirnames, filenames in os.walk(folder, followlinks=False):
        base = Path(root).relative_to(folder)
        for name in dirnames:
            rel = (base / name).as_posix()
            (files if (Path(root) / name).is_symlink() else dirs).add(rel)
        files.update((base / name).as_posix() for name in filenames)
    return files, dirs


def ownership(folder: Path) -> str | None:
    """Why ``folder`` may not be replaced by ``--force``; None if optstroke wrote it and nothing else is in it.

    A folder is optstroke's when its marker lists every file in it, or (for folders written
    before the marker) when its result.json or partial.json is optstroke's and every file has
    a name that optstroke writes. An empty folder holds nothing to lose and may be replaced.
    """
    top = sorted(os.listdir(folder))
    if not top:
        return None
    marker = _read_json(folder / MARKER)
    if isinstance(marker, dict) and marker.get("written_by") == "optstroke" and isinstance(marker.get("files"), list):
        files, dirs = _entries(folder)
        listed = {str(f) for f in marker["files"]} | {MARKER}
        needed = {p.as_posix() for f in listed for p in Path(f).parents if p != Path(".")}
        foreign = sorted(files - listed) + sorted(dirs - needed)
    else:
        result, partial = _read_json(folder / "result.json"), _read_json(folder / "partial.json")
        legacy = isinstance(result, dict) and "version" in result
        legacy = legacy or (isinstance(partial, dict) and partial.get("partial") is True)
        if not legacy:  # named from the top level alone: a large foreign tree is not walked
            return f"holds {top[0]!r}, which optstroke did not write (the folder has no {MARKER})"
        foreign = [name for name in top if name not in LEGACY_NAMES or not (folder / name).is_file()]
    if foreign:
        return f"holds {foreign[0]!r}, which optstroke did not write"
    return None


def _holds(outer: Path, inner: Path) -> bool:
    """True if ``outer`` is ``inner`` or a folder above it (both resolved)."""
    return outer == inner or outer in inner.parents


def check_protected(out: Path, protect: Iterable[tuple[Path, str]] = (), label: str = "--out") -> None:
    """Refuse ``out`` when it is, or holds, the current folder, the home folder or a protected path.

    ``protect`` holds ``(path, what)`` pairs such as ``(problem_file, "the problem file")``.
    """
    target = out.expanduser().resolve()
    guarded = [(Path.cwd(), "the current folder"), *protect]
    try:
        guarded.append((Path.home(), "the home folder"))
    except RuntimeError:  # no home folder known: nothing to protect there
        pass
    for path, what in guarded:
        inner = path.expanduser().resolve()
        if _holds(target, inner):
            where = f"is {what}" if target == inner else f"holds {what} ({path})"
            raise OutputError(f"{label} {out}: {where}; optstroke never replaces it; choose a new folder")


def probe_writable(out: Path, label: str = "--out") -> None:
    """Check that ``out`` can be created: make its missing parents and a file beside it, then remove both."""
    target = out.absolute()
    created: list[Path] = []
    try:
        missing = []
        parent = target.parent
        while not parent.exists() and parent != parent.parent:
            missing.append(parent)
            parent = parent.parent
        for folder in reversed(missing):
            folder.mkdir()
            created.append(folder)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.probe-", dir=target.parent)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise OutputError(f"{label} {out}: cannot be written ({reason}); choose a folder you can write to") from None
    finally:
        for folder in reversed(created):
            try:
                folder.rmdir()
            except OSError:
                pass


def check_output_dir(
    out: Path, force: bool, protect: Iterable[tuple[Path, str]] = (), label: str = "--out", probe: bool = True
) -> None:
    """Refuse an output folder that cannot be written, or that ``--force`` may not replace.

    Raises
    ------
    OutputExistsError
        ``out`` is a folder optstroke wrote and ``force`` is false.
    OutputError
        ``out`` is a file or symbolic link, a folder holding anything optstroke did not
        write, the current or home folder or one above them, or holds a protected path
        (the problem file); or it cannot be created.
    """
    check_protected(out, protect, label)
    if out.is_symlink():
        raise OutputError(f"{label} {out}: is a symbolic link; optstroke writes only real folders; choose another")
    if out.exists():
        if not out.is_dir():
            raise OutputError(
                f"{label} {out}: is a file; optstroke replaces only folders it wrote, even with --force; choose another"
            )
        why = ownership(out)
        if why is not None:
            raise OutputError(f"{label} {out}: {why}; --force replaces only a folder optstroke wrote; choose another")
        if not force:
            raise OutputExistsError(f"{out}: already exists; choose another {label} or pass --force to replace it")
    if probe:
        probe_writable(out, label)


def write_marker(folder: Path, files: Iterable[str]) -> None:
    """Write the marker that lists the files optstroke wrote into ``folder``."""
    names = sorted({str(f) for f in files} - {MARKER})
    info = {"written_by": "optstroke", "version": __version__, "files": names}
    write_text_atomic(folder / MARKER, json.dumps(info, indent=2))


def note_written(path: Path) -> None:
    """Add ``path``, a file optstroke wrote into a folder carrying the marker, to that folder's list."""
    marker = _read_json(path.parent / MARKER)
    if isinstance(marker, dict) and marker.get("written_by") == "optstroke" and isinstance(marker.get("files"), list):
        write_marker(path.parent, [*map(str, marker["files"]), path.name])


def _files_in(folder: Path) -> list[str]:
    return sorted(_entries(folder)[0])


@contextmanager
def staged_output_dir(out: Path, force: bool) -> Iterator[Path]:
    """Yield a temporary sibling folder; on success it replaces ``out`` in one rename.

    ``out`` is re-checked (:func:`check_output_dir`) before and after the body, so only a
    folder that optstroke wrote is ever replaced. The new folder gets the marker that lists
    its files. If the body raises (or is interrupted), ``out`` is left as it was and the
    staging folder is removed.
    """
    check_output_dir(out, force, probe=False)
    out = out.absolute()
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        yield stage
        write_marker(stage, _files_in(stage))
        check_output_dir(out, force, probe=False)  # nothing foreign arrived meanwhile
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    os.chmod(stage, DIR_MODE)
    with interrupt.deferred():  # once begun, the renames finish: out is the old folder or the new, never neither
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, old / "previous")
            os.replace(stage, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, out)


def partial_dir(out: Path) -> Path:
    """Where an interrupted run keeps its partial result: ``OUT.partial`` beside ``OUT``."""
    return out.with_name(out.name + ".partial")


def check_run_output(out: Path, force: bool, protect: Iterable[tuple[Path, str]] = (), label: str = "--out") -> Path:
    """Check ``out`` (:func:`check_output_dir`) and its ``OUT.partial``, before any work; returns the latter.

    ``OUT.partial`` must be absent or a folder that optstroke wrote, since an interrupted run
    writes there and a finished one removes it.
    """
    check_output_dir(out, force, protect, label)
    partial = partial_dir(out)
    if partial.is_symlink() or (partial.exists() and not partial.is_dir()):
        raise OutputError(f"{partial}: is not a folder; optstroke keeps interrupted runs there; move it away")
    if partial.exists():
        why = ownership(partial)
        if why is not None:
            raise OutputError(f"{partial}: {why}; optstroke keeps interrupted runs there; move it away")
    return partial


def remove_owned(folder: Path) -> bool:
    """Remove ``folder`` if optstroke wrote it and it holds nothing else; True if removed."""
    if folder.is_symlink() or not folder.is_dir() or ownership(folder) is not None:
        return False
    shutil.rmtree(folder)
    return True


def mark_gif(path: Path) -> None:
    """Insert a GIF comment extension naming optstroke after the header and global colour table."""
    data = path.read_bytes()
    if data[:6] not in (b"GIF87a", b"GIF89a") or len(data) < 13:
        raise ValueError(f"{path} is not a GIF")
    packed = data[10]
    head = 13 + (3 * 2 ** ((packed & 0x07) + 1) if packed & 0x80 else 0)
    text = GIF_COMMENT + f" {__version__}".encode()
    comment = b"\x21\xfe" + bytes([len(text)]) + text + b"\x00"
    path.write_bytes(b"GIF89a" + data[6:head] + comment + data[head:])


def is_optstroke_gif(path: Path) -> bool:
    """True if ``path`` is a GIF whose comment says optstroke wrote it."""
    try:
        from PIL import Image

        with Image.open(path) as image:
            return image.format == "GIF" and bytes(image.info.get("comment", b"")).startswith(GIF_COMMENT)
    except Exception:  # anything unreadable is not ours
        return False


def check_output_file(out: Path, force: bool, protect: Iterable[tuple[Path, str]] = (), label: str = "--out") -> None:
    """Refuse an output GIF that cannot be written, or that ``--force`` may not replace (not optstroke's)."""
    check_protected(out, protect, label)
    if out.is_symlink() or (out.exists() and not out.is_file()):
        raise OutputError(f"{label} {out}: is not a plain file; choose another file name")
    if out.exists():
        if not is_optstroke_gif(out):
            raise OutputError(
                f"{label} {out}: is a file optstroke did not write; --force replaces only its own GIFs; choose another"
            )
        if not force:
            raise OutputExistsError(f"{out}: already exists; choose another {label} or pass --force to replace it")
    probe_writable(out, label)


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def write_summary(stage: Path, data: dict[str, Any], markdown: list[str]) -> None:
    """``result.json`` and ``README.md`` of a reproduction, in its staging folder."""
    write_text_atomic(stage / "result.json", to_json(data))
    write_text_atomic(stage / "README.md", "\n".join(markdown) + "\n")
