"""The mutation run: apply each mutant of ``mutants.toml`` in a temporary copy, run its tests, report kills.

    python tests/mutation/mutate.py                  # every mutant; writes docs/mutation.md
    python tests/mutation/mutate.py ID [ID ...]      # some mutants; prints, writes a report only with --report
    python tests/mutation/mutate.py --jobs 2 --report PATH --timeout SECONDS
    python tests/mutation/mutate.py --check          # only check the list (snippets, test nodes) and stop

A mutant is an exact snippet of one file (it must occur there exactly once, else the list is refused: that is
how the list keeps up with the code), its replacement, the tests that should fail on it and a one-line
description. The working tree is never modified: the tracked and untracked (not ignored) files are copied to
a temporary folder, one copy per job; there each mutant is applied, its tests run with
``-x -q -p no:cacheprovider`` and PYTHONPATH on the copy, and the file restored. First the union of every
listed test runs on the unmutated copy: a failure there is an error, not a kill. Exit status: 0 when every
survivor is argued equivalent (its ``equivalent`` field), 1 when one is not, 2 for a refused list, 3 for a
failing baseline, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mutant_list import MUTANTS, ROOT, ListError, Mutant, list_problems, load_mutants, snippet_line

HERE = Path(__file__).resolve().parent
REPORT = Path("docs/mutation.md")
RECORD_ENV = "OPTSTROKE_MUTATION_RECORD"  # as in mutation_recorder.py
PYTEST_FLAGS = ["-o", "addopts=", "-x", "-q", "-p", "no:cacheprovider", "-p", "mutation_recorder", "--no-header"]


class StoppedError(Exception):
    """The run was stopped (Ctrl-C or SIGTERM)."""


@dataclass
class Outcome:
    """What the tests did on one mutant: ``killed``, ``timeout`` or ``survived``."""

    mutant: Mutant
    status: str
    killer: str
    seconds: float
    line: int


def source_files(root: Path) -> list[str]:
    """Files of the working tree as it is: git's tracked and untracked-but-not-ignored files, no byte code."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=root,
            capture_output=True,
            check=True,
        ).stdout.decode()
        names = [n for n in out.split("\0") if n]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout: every file but hidden folders
        names = [
            p.relative_to(root).as_posix()
            for p in root.rglob("*")
            if p.is_file() and not any(part.startswith(".") for part in p.relative_to(root).parts)
        ]
    return [n for n in names if (root / n).is_file() and "__pycache__" not in n and not n.endswith(".pyc")]


def copy_tree(root: Path, names: list[str], into: Path) -> Path:
    """Copy ``names`` (relative to ``root``) into the new folder ``into``."""
    for name in names:
        target = into / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / name, target)
    return into


def git_state(root: Path, report: Path | None) -> str:
    """``commit abc123 (clean)`` or ``commit abc123 plus uncommitted changes to N files`` (the report aside)."""
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, check=True, text=True)
        status = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, check=True, text=True)
    except (OSError, subprocess.CalledProcessError):
        return "not a git checkout"
    skip = None if report is None else report.resolve()
    changed = [ln[3:] for ln in status.stdout.splitlines() if skip is None or (root / ln[3:]).resolve() != skip]
    tail = "(clean)" if not changed else f"plus uncommitted changes ({len(changed)} in git status)"
    return f"commit {head.stdout.strip()[:12]} {tail}"


class Runner:
    """Runs pytest in the copies, one process group per run, all of them stopped by :meth:`stop`."""

    def __init__(self, python: str = sys.executable) -> None:
        self.python = python
        self.active: set[subprocess.Popen[bytes]] = set()
        self.lock = threading.Lock()
        self.stopping = threading.Event()

    def pytest(self, copy: Path, tests: list[str], timeout: float | None, record: Path, x: bool = True) -> dict:
        """Run ``tests`` in ``copy``: exit code, seconds, whether it timed out, the records and the output's tail."""
        if self.stopping.is_set():
            raise StoppedError
        env = dict(os.environ)
        path = [str(copy), str(HERE), *filter(None, env.get("PYTHONPATH", "").split(os.pathsep))]  # HERE: the recorder
        env["PYTHONPATH"] = os.pathsep.join(path)
        env.update({RECORD_ENV: str(record), "PYTHONDONTWRITEBYTECODE": "1"})  # no stale byte code of a mutant
        flags = PYTEST_FLAGS if x else [f for f in PYTEST_FLAGS if f != "-x"]
        record.unlink(missing_ok=True)
        log = record.with_suffix(".log")
        t0 = time.monotonic()
        with open(log, "wb") as out:
            proc = subprocess.Popen(
                [self.python, "-m", "pytest", *flags, *tests],
                cwd=copy,
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,  # Ctrl-C reaches this script alone, which stops the whole group
            )
            with self.lock:
                self.active.add(proc)
            timed_out = False
            try:
                proc.wait(timeout)
                sweep_group(proc)
            except subprocess.TimeoutExpired:
                timed_out = True
                stop_group(proc)
            finally:
                with self.lock:
                    self.active.discard(proc)
        if self.stopping.is_set():
            raise StoppedError
        lines = record.read_text(encoding="utf-8").splitlines() if record.exists() else []
        tail = log.read_text(encoding="utf-8", errors="replace")[-3000:]
        return {
            "rc": proc.returncode,
            "seconds": time.monotonic() - t0,
            "timed_out": timed_out,
            "records": [json.loads(ln) for ln in lines],
            "tail": tail,
        }

    def stop(self) -> None:
        """Stop every running pytest (and its children) and refuse new runs."""
        self.stopping.set()
        with self.lock:
            running = list(self.active)
        for proc in running:
            stop_group(proc)


def stop_group(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM to the process group of ``proc``, SIGKILL after 5 s, then SIGKILL to what is left of the group."""
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 30.0)):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            return
        try:
            proc.wait(wait)
            break
        except subprocess.TimeoutExpired:
            continue
    sweep_group(proc)


def sweep_group(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL to the processes a finished pytest left in its group (children of the tests), if any."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def covers(entry: str, nodeid: str) -> bool:
    """True when the test ``nodeid`` is, or lies within, the listed ``entry`` (a file or a node)."""
    return nodeid == entry or nodeid.startswith((entry + "::", entry + "["))


def union(mutants: list[Mutant]) -> list[str]:
    """Every listed test once, a node dropped when its file is listed whole."""
    entries = sorted({t for m in mutants for t in m.tests})
    return [e for e in entries if not any(o != e and covers(o, e) for o in entries)]


def baseline(runner: Runner, copies: list[Path], mutants: list[Mutant], work: Path) -> dict[str, float]:
    """Run the union of the listed tests on the unmutated copies (split by file over the copies).

    Returns the seconds of each test; raises :class:`RuntimeError` naming every test that failed.
    """
    entries = union(mutants)
    chunks: list[list[str]] = [[] for _ in copies]
    for i, file in enumerate(sorted({e.split("::")[0] for e in entries})):
        chunks[i % len(copies)] += [e for e in entries if e.split("::")[0] == file]
    pool = ThreadPoolExecutor(len(copies))
    try:
        futures = [
            pool.submit(runner.pytest, copy, chunk, None, work / f"baseline-{i}.jsonl", False)
            for i, (copy, chunk) in enumerate(zip(copies, chunks, strict=True))
            if chunk
        ]
        runs = [f.result() for f in futures]
    except BaseException:
        runner.stop()  # before waiting for the threads, whose pytest runs would otherwise go on
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    seconds: dict[str, float] = {}
    failed = []
    for run in runs:
        for r in run["records"]:
            seconds[r["nodeid"]] = seconds.get(r["nodeid"], 0.0) + float(r["seconds"])
            if r["outcome"] == "failed":
                failed.append(r["nodeid"])
        if run["rc"] != 0 and not failed:
            failed.append(f"pytest exit {run['rc']}:\n{run['tail']}")
    empty = [e for e in entries if not any(covers(e, n) for n in seconds)]
    if failed or empty:
        raise RuntimeError(
            "the unmutated code fails its listed tests (fix them first; this is not a kill):\n  "
            + "\n  ".join(failed + [f"{e}: collected nothing" for e in empty])
        )
    return seconds


def run_mutant(runner: Runner, copy: Path, m: Mutant, timeout: float, work: Path) -> Outcome:
    """Apply ``m`` in ``copy``, run its tests, restore the file (even when interrupted)."""
    path = copy / m.file
    text = path.read_text(encoding="utf-8")
    line = snippet_line(text, m.original)
    try:
        path.write_text(text.replace(m.original, m.replacement, 1), encoding="utf-8")
        run = runner.pytest(copy, list(m.tests), timeout, work / f"{m.id}.jsonl")
    finally:
        path.write_text(text, encoding="utf-8")
    if run["timed_out"]:
        return Outcome(m, "timeout", f"timeout after {timeout:.0f} s", run["seconds"], line)
    if run["rc"] == 0:
        return Outcome(m, "survived", "", run["seconds"], line)
    failed = [r for r in run["records"] if r["outcome"] == "failed"]
    killer = failed[0]["nodeid"] + (" (collection)" if failed[0]["when"] == "collect" else "") if failed else ""
    return Outcome(m, "killed", killer or f"pytest exit {run['rc']}", run["seconds"], line)


def set_timeout(m: Mutant, seconds: dict[str, float], fixed: float | None) -> float:
    """The mutant's time limit: ``fixed``, or 60 s plus three times its tests' baseline time."""
    if fixed is not None:
        return fixed
    return 60.0 + 3.0 * sum(s for n, s in seconds.items() if any(covers(t, n) for t in m.tests))


def kill_rate(outcomes: list[Outcome]) -> float:
    """Killed (timeouts included) over all mutants."""
    return sum(o.status != "survived" for o in outcomes) / max(len(outcomes), 1)


def cell(text: str) -> str:
    """Text safe in a markdown table cell."""
    return text.replace("|", "\\|").replace("\n", " ")


HOW_TO = """\
How to run it (from the project root, with the test extras installed):

```
python tests/mutation/mutate.py                  # every mutant, one at a time; rewrites this page
python tests/mutation/mutate.py ID [ID ...]      # some mutants; prints, writes a page only with --report PATH
python tests/mutation/mutate.py --jobs 2         # two mutants at a time (the default 1 leaves a core free)
python tests/mutation/mutate.py --timeout 600    # a fixed time limit per mutant (default 60 s + 3 x baseline)
python tests/mutation/mutate.py --check          # only check the list against the code, as the tests do
```

The mutants are in `tests/mutation/mutants.toml`: each is an exact snippet of one file (it must occur there
exactly once, or the list is refused; `tests/test_mutation_list.py` checks this in the default suite), its
replacement, the tests that should fail on it, a one-line description and, for a mutant the tests cannot catch,
the argument that it is equivalent (`equivalent = "..."`). The run never touches the working tree: it copies
the tracked and untracked (not ignored) files to a temporary folder, checks that the unmutated copy passes
every listed test, then applies each mutant there in turn and runs its tests with `-x -q -p no:cacheprovider`.
A mutant is killed when a test fails (a timeout counts as killed, and is shown as one); a survivor with no
argument that it is equivalent is a defect of the tests. New code brings new mutants: add them to the list."""


def report_text(outcomes: list[Outcome], state: str, version: str, seconds: float, base_seconds: float) -> str:
    """The markdown report: header, numbers, the table of every mutant, and each survivor's argument."""
    killed = [o for o in outcomes if o.status == "killed"]
    timeouts = [o for o in outcomes if o.status == "timeout"]
    survivors = [o for o in outcomes if o.status == "survived"]
    argued = [o for o in survivors if o.mutant.equivalent]
    lines = [
        "# Mutation testing",
        "",
        "<!-- Written by tests/mutation/mutate.py: do not edit by hand; re-run it. -->",
        "",
        "Realistic small mistakes, applied to the code one at a time: the tests must fail on each.",
        "",
        HOW_TO,
        "",
        "## The last run",
        "",
        "| | |",
        "| --- | --- |",
        f"| date | {datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')} |",
        f"| optstroke version | {version} |",
        f"| code | {state} |",
        f"| mutants | {len(outcomes)} |",
        f"| killed | {len(killed) + len(timeouts)} (of which {len(timeouts)} by a timeout) |",
        f"| survived | {len(survivors)} ({len(argued)} argued equivalent, {len(survivors) - len(argued)} defects) |",
        f"| kill rate | **{100 * kill_rate(outcomes):.1f} %** |",
        f"| total time | {seconds / 60:.1f} min (of which the baseline {base_seconds / 60:.1f} min) |",
        "",
        "## Every mutant",
        "",
        "| id | where | what it changes | source | outcome | time |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for o in outcomes:
        verdict = {
            "killed": f"killed by `{o.killer}`",
            "timeout": f"killed: {o.killer}",
            "survived": "**survived**" + (" (equivalent)" if o.mutant.equivalent else ""),
        }[o.status]
        where = f"`{o.mutant.file}:{o.line}`"
        row = [f"`{o.mutant.id}`", where, cell(o.mutant.description), cell(o.mutant.source or "-"), verdict]
        lines.append("| " + " | ".join([*row, f"{o.seconds:.0f} s"]) + " |")
    lines += ["", "## Survivors", ""]
    if not survivors:
        lines.append("None: every mutant was killed.")
    for o in survivors:
        argument = o.mutant.equivalent or (
            "**Defect: no argument that this mutant is equivalent.** The listed tests"
            f" ({', '.join(f'`{t}`' for t in o.mutant.tests)}) pass on it: a test must fail on this change,"
            " or the mutant be argued equivalent in its `equivalent` field."
        )
        lines.append(f"- `{o.mutant.id}` ({o.mutant.description}): {argument}")
    return "\n".join(lines) + "\n"


def write_atomic(path: Path, text: str) -> None:
    """Write ``path`` through a temporary file in its folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    with os.fdopen(fd, "w", encoding="utf-8") as handle:
        handle.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def version_of(root: Path) -> str:
    """The optstroke version of the copy, read from its version module."""
    path = root / "optstroke" / "version.py"
    found = re.search(r'__version__\s*=\s*"([^"]+)"', path.read_text()) if path.is_file() else None
    return found.group(1) if found else "unknown"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    doc = (__doc__ or "").split("\n\n")[0]
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("ids", nargs="*", metavar="ID", help="run only these mutants (default: all)")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at a time (default 1)")
    parser.add_argument("--report", type=Path, help=f"write the report here (default {REPORT} for a whole run)")
    parser.add_argument("--timeout", type=float, help="seconds per mutant (default 60 + 3 x its tests' baseline)")
    parser.add_argument("--list", type=Path, help=f"the mutant list (default {MUTANTS})")
    parser.add_argument("--root", type=Path, default=ROOT, help="the project to mutate (default: this checkout)")
    parser.add_argument("--check", action="store_true", help="only check the list against the code")
    args = parser.parse_args(argv)
    if args.jobs < 1 or (args.timeout is not None and args.timeout <= 0):
        parser.error("--jobs is at least 1 and --timeout positive")
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the mutants; see the module docstring for the exit status."""
    args = parse_args(argv)
    root = args.root.resolve()
    listed = args.list or root / MUTANTS
    try:
        mutants = load_mutants(listed)
        problems = list_problems(mutants, root)
        unknown = sorted(set(args.ids) - {m.id for m in mutants})
        problems += [f"{i}: no such mutant in {listed}" for i in unknown]
        if problems:
            raise ListError("\n".join(problems))
    except ListError as exc:
        print(f"error: the mutant list is refused:\n{exc}", file=sys.stderr)
        return 2
    if args.check:
        print(f"{len(mutants)} mutants: every snippet occurs once and every test node exists")
        return 0
    chosen = [m for m in mutants if not args.ids or m.id in args.ids]
    report = args.report or (None if args.ids else root / REPORT)
    state = git_state(root, report)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    runner = Runner()
    work = Path(tempfile.mkdtemp(prefix="optstroke-mutation-"))
    t0 = time.monotonic()
    try:
        names = source_files(root)
        copies = [copy_tree(root, names, work / f"copy-{i}") for i in range(min(args.jobs, len(chosen)))]
        print(f"{len(chosen)} mutants, {len(copies)} at a time; baseline: the listed tests on the unmutated copy")
        try:
            seconds = baseline(runner, copies, chosen, work)
        except RuntimeError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 3
        base = time.monotonic() - t0
        print(f"baseline passed in {base:.0f} s")
        outcomes = run_all(runner, copies, chosen, seconds, args.timeout, work)
    except (KeyboardInterrupt, StoppedError):
        runner.stop()
        print("interrupted: the working tree is untouched; the temporary copies are removed", file=sys.stderr)
        return 130
    finally:
        runner.stop()
        shutil.rmtree(work, ignore_errors=True)
    total = time.monotonic() - t0
    summarise(outcomes, total)
    if report is not None:
        write_atomic(report, report_text(outcomes, state, version_of(root), total, base))
        print(f"report written to {report}")
    return 1 if any(o.status == "survived" and not o.mutant.equivalent for o in outcomes) else 0


def run_all(
    runner: Runner, copies: list[Path], chosen: list[Mutant], seconds: dict[str, float], fixed: float | None, work: Path
) -> list[Outcome]:
    """Every chosen mutant, ``len(copies)`` at a time (each copy holds one mutant at a time), in list order."""
    free = list(copies)
    lock = threading.Lock()

    def one(m: Mutant) -> Outcome:
        with lock:
            copy = free.pop()
        try:
            return run_mutant(runner, copy, m, set_timeout(m, seconds, fixed), work)
        finally:
            with lock:
                free.append(copy)

    pool = ThreadPoolExecutor(len(copies))
    try:
        futures = {pool.submit(one, m): m for m in chosen}
        done: dict[str, Outcome] = {}
        for n, future in enumerate(as_completed(futures), 1):
            o = future.result()
            done[o.mutant.id] = o
            what = {"killed": f"killed by {o.killer}", "timeout": o.killer, "survived": "SURVIVED"}[o.status]
            print(f"[{n}/{len(chosen)}] {o.mutant.id}: {what} ({o.seconds:.0f} s)", flush=True)
    except BaseException:
        runner.stop()  # before waiting for the threads, whose pytest runs would otherwise go on
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return [done[m.id] for m in chosen]


def summarise(outcomes: list[Outcome], total: float) -> None:
    """Print the kill rate and the survivors."""
    survivors = [o for o in outcomes if o.status == "survived"]
    timeouts = sum(o.status == "timeout" for o in outcomes)
    print(
        f"killed {len(outcomes) - len(survivors)} of {len(outcomes)} ({100 * kill_rate(outcomes):.1f} %, {timeouts}"
        f" by timeout) in {total / 60:.1f} min"
    )
    for o in survivors:
        print(f"  survived: {o.mutant.id}" + (" (argued equivalent)" if o.mutant.equivalent else " (DEFECT)"))


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.exit(main())
