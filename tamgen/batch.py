"""Batches: many packs from one spec, on a pool of processes (``tamgen batch SPEC -o DIR``).

The spec (:mod:`tamgen.batch_spec`) is read, expanded and checked before
anything runs.  Each pack is generated in a worker process and written
atomically to ``DIR/NAME``; a pack that fails is reported by name and leaves
nothing behind, and the others carry on.  A pack already in ``DIR`` that was
made from the same entry (same preset, seed, parameters, stroke image and
tamgen version: its manifest's ``batch.fingerprint``) is skipped unless
``force``.  At the end ``DIR/index.json`` lists every pack and
``DIR/index.png`` shows them all, one row each, to pick a variant from.

A pack's bytes depend only on its entry, never on the number of jobs or the
order in which workers finish, and so do the index and its contact sheet.
"""

from __future__ import annotations

import contextlib
import errno
import multiprocessing
import os
import queue as queue_module
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .atomic import recover_leftovers, write_failure
from .batch_index import INDEX_FORMAT, INDEX_JSON, INDEX_PNG, pack_manifest, write_index
from .batch_spec import BatchJob
from .documents import DocumentError, read_json
from .errors import InputNotFoundError, TamgenError
from .pack import write_pack
from .signals import ENDING, interrupt_of, process_alive


@dataclass
class BatchResult:
    """What a batch run did.

    Attributes
    ----------
    generated, skipped : list of str
        Names of the packs written now, and of those already complete.
    failed : dict of str to str
        Name of every pack that failed, with its one-line reason.
    index : Path
        The written ``index.json``.
    """

    generated: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    index: Path | None = None


def default_jobs() -> int:
    """The CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def run_batch(jobs: list[BatchJob], out: str | os.PathLike, n_jobs: int = 1,
              force: bool = False, progress: Callable[[int], None] | None = None,
              on_failure: Callable[[str, str], None] | None = None,
              spec_name: str | None = None) -> BatchResult:
    """Generate every pack of ``jobs`` into the folder ``out``.

    Parameters
    ----------
    jobs : list of BatchJob
        From :func:`tamgen.batch_spec.read_spec`.
    out : path-like
        The batch folder: created when missing; an existing one must be empty
        or a batch folder.
    n_jobs : int
        Worker processes; 1 runs in this process.  Workers import the
        calling script as ``__main__`` (Python's multiprocessing), so a script
        that runs a batch with ``n_jobs > 1`` needs the
        ``if __name__ == "__main__":`` guard.
    force : bool
        Regenerate packs that are already complete, and replace packs in
        ``out`` that were made with other parameters.
    progress : callable, optional
        Called with a step count as work completes;
        :func:`batch_steps` of the packs to run in all.
    on_failure : callable, optional
        Called with a pack's name and reason as soon as it fails.
    spec_name : str, optional
        Recorded in the index.

    Returns
    -------
    BatchResult
    """
    out = Path(out)
    todo, replace, skipped = plan_batch(jobs, out, force)
    progress = progress or (lambda n: None)
    on_failure = on_failure or (lambda name, why: None)
    result = BatchResult(skipped=skipped)
    created = not out.is_dir()
    try:
        if created:
            out.mkdir()
        write_index(out, jobs, {}, spec_name, pending={j.name for j in todo})
    except OSError as exc:
        if created:
            with contextlib.suppress(OSError):
                out.rmdir()  # only while nothing is in it
        raise write_failure(exc, out) from None

    def finished(job: BatchJob, error: str | None) -> None:
        if error is None:
            result.generated.append(job.name)
        else:
            result.failed[job.name] = error
            on_failure(job.name, error)

    if n_jobs <= 1 or len(todo) <= 1:
        from .generator import progress_steps

        for job in todo:
            tally = _Tally(progress, progress_steps(job.params))
            finished(job, _run_one(job.to_worker(), str(out), job.name in replace, tally))
            tally.finish()
    else:
        _run_pool(todo, out, replace, min(n_jobs, len(todo)), progress, finished)
    order = {job.name: i for i, job in enumerate(jobs)}
    result.generated.sort(key=order.get)
    try:
        result.index = write_index(out, jobs, result.failed, spec_name)
    except OSError as exc:
        raise write_failure(exc, out / INDEX_JSON) from None
    return result


def plan_batch(jobs: list[BatchJob], out: str | os.PathLike, force: bool = False
               ) -> tuple[list[BatchJob], set[str], list[str]]:
    """What a run would do, checked before any work.

    Returns
    -------
    todo : list of BatchJob
        The packs to generate.
    replace : set of str
        Names among them whose folder exists (tamgen's own, to be replaced).
    skipped : list of str
        Names of the packs already complete.

    Raises
    ------
    TamgenError
        The folder is not a batch folder, a pack's folder holds something tamgen
        did not write, or packs made with other parameters are in the way
        without ``force``.
    """
    out = Path(out)
    _look_up(out)
    _check_lengths(out, jobs)
    if out.is_dir():
        # A run killed midway left temporary packs and index files: clean them first
        # (only names of tamgen's own pattern, .NAME.tmp-PID-*, of dead processes).
        for name in (INDEX_JSON, INDEX_PNG, *(job.name for job in jobs)):
            recover_leftovers(out / name)
    out = _check_folder(out)
    todo, replace, skipped, stale = [], set(), [], []
    for job in jobs:
        state = pack_state(out / job.name, job, force)
        if state == "complete" and not force:
            skipped.append(job.name)
            continue
        if state == "stale" and not force:
            stale.append(job.name)
        if state != "missing":
            replace.add(job.name)
        todo.append(job)
    if stale:
        names = ", ".join(stale[:3]) + (", ..." if len(stale) > 3 else "")
        raise TamgenError(f"{len(stale)} pack(s) in {out} were made with other parameters "
                          f"({names}); pass --force to regenerate them")
    return todo, replace, skipped


def batch_steps(jobs: list[BatchJob]) -> int:
    """How many progress steps generating ``jobs`` reports."""
    from .generator import progress_steps

    return sum(progress_steps(job.params) for job in jobs)


def pack_state(folder: Path, job: BatchJob, force: bool = False) -> str:
    """``missing``, ``complete`` (made from this job), or ``stale`` (another tamgen pack).

    Raises
    ------
    TamgenError
        When the pack would be replaced (``stale``, or ``complete`` with ``force``)
        but holds something tamgen did not write.
    """
    from .ownership import not_owned_reason

    if not folder.exists() and not folder.is_symlink():
        return "missing"
    manifest = pack_manifest(folder)
    batch = (manifest or {}).get("batch")
    complete = (isinstance(batch, dict) and batch.get("fingerprint") == job.fingerprint()
                and all((folder / name).is_file() for row in manifest.get("files", [])
                        for name in row))
    state = "complete" if complete else "stale"
    if state == "stale" or force:
        reason = "is not a tamgen pack" if manifest is None else not_owned_reason(folder)
        if reason is not None:
            raise TamgenError(f"{folder} {reason}; move it (or those files) away or rename "
                              "the entry")
    return state


def _look_up(path: Path) -> None:
    """Refuse, in one line, a path the system cannot look up (not one that is missing).

    ``Path.exists`` says False for a link loop or a name too long, so such an output
    used to pass every check and fail at ``mkdir`` ("File exists") or in a traceback.
    """
    try:
        os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        if os.path.islink(path):
            raise TamgenError(f"{path} is a symbolic link to nothing (its target is "
                              "missing); remove it or give another folder") from None
    except OSError as exc:
        shown = str(path) if len(str(path)) <= 120 else str(path)[:100] + "..."
        if exc.errno == errno.ELOOP:
            raise TamgenError(f"{shown}: too many levels of symbolic links (a link loop); "
                              "give a real folder") from None
        if exc.errno == errno.ENAMETOOLONG:
            raise TamgenError(f"{shown} ({len(os.fsencode(path))} bytes): the path is too "
                              "long for this system; give a shorter output folder or pack "
                              "names") from None
        raise TamgenError(f"{shown}: {exc.strerror}") from None


# The longest path a pack writes below the batch folder, beyond the pack's own name:
# the temporary sibling's ".NAME.tmp-PID-XXXXXXXX/" and a level file's name.
_PACK_PATH_EXTRA = len("/..tmp-4194304-xxxxxxxx/tone63_mip11.png.tmp-xxxxxxxx")


def _check_lengths(out: Path, jobs: list[BatchJob]) -> None:
    """Refuse up front a batch whose pack paths would be longer than the system allows."""
    try:
        limit = os.pathconf(out if out.is_dir() else (out.parent if str(out.parent) else "."),
                            "PC_PATH_MAX")
    except (OSError, ValueError):
        limit = 4096
    base = len(os.fsencode(os.path.abspath(out)))
    for job in jobs:
        if base + len(os.fsencode(job.name)) + _PACK_PATH_EXTRA >= limit:
            raise TamgenError(f"pack {job.name[:40]!r}: its files' paths in the batch folder "
                              f"would be longer than this system's {limit} bytes; give a "
                              "shorter output folder or pack names")


def _check_folder(out: Path) -> Path:
    """Refuse a batch folder that is a file, another folder's content, or has no parent."""
    _look_up(out)
    if out.exists() and not out.is_dir():
        raise TamgenError(f"{out} is a file; give a folder for the batch")
    if out.is_dir():
        if any(out.iterdir()) and _read_index(out / INDEX_JSON) is None:
            raise TamgenError(f"{out} is not empty and holds no tamgen batch index; "
                              "choose a new or empty folder")
        return out
    parent = out.parent if str(out.parent) else Path(".")
    _look_up(parent)
    if not parent.is_dir():
        raise InputNotFoundError(f"the folder {parent} does not exist; create it first")
    return out


def _read_index(path: Path) -> dict[str, Any] | None:
    try:
        data = read_json(path, 64 << 20)
    except (OSError, DocumentError):
        return None
    return data if isinstance(data, dict) and data.get("format") == INDEX_FORMAT else None


# -- running one pack (in a worker or in this process) ------------------------

_progress_queue = None
# Set in a worker once Ctrl-C reached it: the pack being drawn stops at its next
# progress report, and the packs still queued are not started.
_interrupted = False
# A worker reports at most this many times per pack, so the pipe stays quiet.
_REPORTS_PER_PACK = 200


# Set in a worker while it draws a pack, so that a worker whose parent died
# finishes cleaning up that pack before it exits.
_busy = False
# How often a worker looks whether its parent is still there, and how long it
# then gives the pack it is drawing to stop and clean up.
_PARENT_POLL = 0.25
_CLEAN_UP_TIME = 30.0


def _init_worker(progress_queue, parent: int | None = None) -> None:
    global _progress_queue
    _progress_queue = progress_queue
    for signum in (signal.SIGINT, *ENDING):
        signal.signal(signum, _on_interrupt)
    if parent is not None:
        threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True,
                         name="tamgen-parent-watch").start()
    progress_queue.put((None, os.getpid()))  # up: Ctrl-C may now reach it


def _exit_with_parent(parent: int) -> None:
    """End this worker when the batch that started it is gone (killed, even by SIGKILL).

    A worker comes from the fork server, not from the batch, and holds pipes the
    pool would wait on forever: without this it outlives a killed batch,
    blocked, with its memory (and the fork server with it).  The pack being drawn
    stops at its next progress report and removes its temporary folder first.
    """
    global _interrupted
    while process_alive(parent):
        time.sleep(_PARENT_POLL)
    _interrupted = True
    deadline = time.monotonic() + _CLEAN_UP_TIME
    while _busy and time.monotonic() < deadline:
        time.sleep(0.05)
    os._exit(1)


def _on_interrupt(signum, frame) -> None:
    # Only a flag: an exception raised at an arbitrary point could strike inside
    # the queue's locks and hang the worker.  The generator stops at its next
    # progress report (_QueueProgress), a safe point between strokes.
    global _interrupted
    _interrupted = True


def _run_one(data: dict[str, Any], out: str, replace: bool,
             progress: Callable[[int], None] | None = None) -> str | None:
    """Generate and write one pack; ``None`` on success, else the reason it failed."""
    from .generator import generate, progress_steps

    global _busy
    if _interrupted:
        return "interrupted"
    _busy = True
    try:
        job = BatchJob.from_json(data)
        if progress is None:
            progress = _QueueProgress(job.name, progress_steps(job.params))
        pack = generate(preset=job.preset, seed=job.seed, params=job.params,
                        progress=progress)
        pack.manifest["name"] = job.name
        pack.manifest["batch"] = {"entry": job.entry, "swept": job.swept,
                                  "fingerprint": job.fingerprint()}
        write_pack(pack, Path(out) / job.name, force=replace)
        if isinstance(progress, _QueueProgress):
            progress.flush()
        return None
    except KeyboardInterrupt:
        return "interrupted"
    except TamgenError as exc:
        return str(exc)
    except MemoryError:
        return "out of memory; lower size or candidates, or run fewer --jobs"
    except OSError as exc:  # atomic_dir words a full disk itself: this is anything else
        return f"could not write the pack ({exc.strerror or exc})"
    except Exception as exc:  # a bug: still report it by name, never stop the batch
        if interrupt_of(exc) is not None:  # Ctrl-C inside a compiled kernel (numba wraps it)
            return "interrupted"
        return f"internal error {type(exc).__name__}: {exc}"
    finally:
        _busy = False


class _Tally:
    """Passes progress on, and tops it up to the pack's share when the pack ends early."""

    def __init__(self, progress: Callable[[int], None], total: int):
        self.progress, self.left = progress, total

    def __call__(self, n: int) -> None:
        n = min(n, self.left)
        if n > 0:
            self.left -= n
            self.progress(n)

    def finish(self) -> None:
        self(self.left)


class _QueueProgress:
    """Forwards a worker's progress to the parent, a few hundred times per pack at most."""

    def __init__(self, name: str, total: int):
        self.name, self.pending = name, 0
        self.chunk = max(1, total // _REPORTS_PER_PACK)

    def __call__(self, n: int) -> None:
        if _interrupted:
            raise KeyboardInterrupt
        self.pending += n
        if self.pending >= self.chunk:
            self.flush()

    def flush(self) -> None:
        if self.pending and _progress_queue is not None:
            _progress_queue.put((self.name, self.pending))
        self.pending = 0


def _pool_context():
    """Where workers come from: a fork server that has imported the generator once.

    Workers never fork from this process (unsafe once it has threads); the fork
    server is a fresh process, and preloading the generator there (numpy, scipy,
    the compiled kernels) spares every worker that start-up.  Where there is no
    fork server (Windows), workers are spawned.
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    from multiprocessing import forkserver

    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["tamgen.generator", "tamgen.batch"])
    if threading.current_thread() is threading.main_thread():
        # The server inherits an ignored SIGINT, so a Ctrl-C during its preload
        # does not print its traceback (its workers install their own handler).
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            forkserver.ensure_running()
        except OSError:
            # The fork server listens on a socket in the temp folder, and a socket's
            # path holds about 107 bytes: under a long TMPDIR it cannot be bound
            # ("AF_UNIX path too long", a traceback).  Spawned workers need no socket.
            return multiprocessing.get_context("spawn")
        finally:
            signal.signal(signal.SIGINT, previous)
    return context


@contextlib.contextmanager
def _sigint_deferred():
    """Hold a Ctrl-C back until the block ends, then raise it (main thread only).

    Masking the signal would not do: any thread (numpy's among them) may take
    it and Python raises it in the main thread regardless.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        raise KeyboardInterrupt


def _run_pool(todo: list[BatchJob], out: Path, replace: set[str], workers: int,
              progress: Callable[[int], None],
              finished: Callable[[BatchJob, str | None], None]) -> None:
    from .generator import progress_steps

    context = _pool_context()
    progress_queue = context.Queue()
    totals = {job.name: progress_steps(job.params) for job in todo}
    reported = dict.fromkeys(totals, 0)
    ready = set()

    def report(name: str, n: int) -> None:
        n = min(n, totals[name] - reported[name])
        if n > 0:
            reported[name] += n
            progress(n)

    def drain() -> None:
        while True:
            try:
                name, n = progress_queue.get_nowait()
            except (queue_module.Empty, OSError, EOFError):
                return
            if name is None:
                ready.add(n)
            else:
                report(name, n)

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=_init_worker, initargs=(progress_queue, os.getpid()))
    died = "its worker process died (out of memory?); run fewer --jobs"
    try:
        futures = {}
        # Submitting starts the workers.  A Ctrl-C before a worker is up (forked
        # and its handler installed) would leave it starting against queues this
        # process is tearing down, so Ctrl-C waits until every worker is up.
        with _sigint_deferred():
            for job in todo:
                try:
                    futures[pool.submit(_run_one, job.to_worker(), str(out),
                                        job.name in replace)] = job
                except BrokenProcessPool:
                    report(job.name, totals[job.name])
                    finished(job, died)
            deadline = time.monotonic() + 300
            while (len(ready) < workers and time.monotonic() < deadline
                   and not all(f.done() for f in futures)):
                drain()
                time.sleep(0.02)
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            drain()
            for future in sorted(done, key=lambda f: todo.index(futures[f])):
                job = futures[future]
                try:
                    error = future.result()
                except BrokenProcessPool:
                    error = died
                report(job.name, totals[job.name])
                finished(job, error)
    except BaseException:
        # Interrupt the workers too (they may not share our terminal), and wait for
        # them to stop and clean up their half-written packs.
        workers = list((getattr(pool, "_processes", None) or {}).values())
        for process in workers:
            with contextlib.suppress(Exception):
                os.kill(process.pid, signal.SIGINT)
        pool.shutdown(wait=True, cancel_futures=True)
        for process in workers:
            # A worker still starting needs this process (and its queues) alive.
            process.join(timeout=30)
        raise
    pool.shutdown(wait=True)
    with contextlib.suppress(Exception):
        progress_queue.close()
