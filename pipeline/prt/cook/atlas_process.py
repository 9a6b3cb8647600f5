"""xatlas runs in a child process that the cooker can kill.

Why: the python-xatlas wheel's task scheduler can hang when an `xatlas.Atlas` is destroyed.
Its destructor sets each worker's wake-up flag and notifies the worker's condition variable
without holding the worker's mutex, so a notification that lands between the worker's check
of the flag and its sleep is lost, and the join that follows waits forever. It is rare (one
CI run in many, about one atlas in many thousands) but it stops a cook dead, in the
destructor, after the work is done. Nothing in-process can bound it: the hung join holds
the GIL's thread inside C++.

So every xatlas job (`unwrap._chart_job`, `unwrap._pack_job`) runs in one long-lived child
(`main`, given the two pipes' descriptors). A job returns its result and the objects
to release (the atlas); the child sends the result first, then releases them and says
"idle". Before the next job the cooker waits at most `release_timeout` seconds for that
"idle"; a child still releasing by then is killed and a fresh one started, which loses
nothing, as the result is already in hand. Results are the same bytes as in-process
xatlas: the child runs the same code on the same arrays.

Messages are pickles, each preceded by its length, over two pipes of their own (the
child's stdout and stderr stay the cooker's, so nothing xatlas prints can corrupt them)."""

from __future__ import annotations

import atexit
import importlib
import os
import pickle
import queue
import resource
import select
import struct
import subprocess
import sys
import threading
import traceback

_HEADER = struct.Struct("<Q")
RELEASE_TIMEOUT = 30.0  # seconds: releasing even a million-triangle atlas takes well under one


class AtlasProcessError(RuntimeError):
    """The child failed to start, died, or raised in a job (its traceback is the message)."""


def _send(fd: int, message) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _receive_exactly(fd: int, count: int) -> bytes:
    chunks, left = [], count
    while left:
        chunk = os.read(fd, min(left, 1 << 24))
        if not chunk:
            raise EOFError("the xatlas child closed its pipe")
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def _receive(fd: int):
    (length,) = _HEADER.unpack(_receive_exactly(fd, _HEADER.size))
    return pickle.loads(_receive_exactly(fd, length))


class AtlasProcess:
    """One child that runs jobs ("module:function", keyword arguments) one at a time.
    `python_path` is prepended to the child's sys.path (tests put their own jobs there)."""

    def __init__(self, *, release_timeout: float = RELEASE_TIMEOUT, python_path: list[str] | None = None):
        self.release_timeout = release_timeout
        self.python_path = list(python_path or [])
        self.restarts = 0        # children killed because they did not finish releasing
        self.peak_rss_bytes = 0  # the largest peak resident size any child reported
        self._child = None
        self._idle = True
        self._lock = threading.Lock()

    def _start(self) -> None:
        to_child_read, to_child_write = os.pipe()
        from_child_read, from_child_write = os.pipe()
        env = dict(os.environ)
        path = self.python_path + [p for p in sys.path if p]
        env["PYTHONPATH"] = os.pathsep.join(path)
        try:
            self._child = _launch([sys.executable, "-c", "from prt.cook.atlas_process import main; main()",
                                   str(to_child_read), str(from_child_write)],
                                  pass_fds=(to_child_read, from_child_write), stdin=subprocess.DEVNULL, env=env)
        except OSError as error:
            for fd in (to_child_read, to_child_write, from_child_read, from_child_write):
                os.close(fd)
            raise AtlasProcessError(f"cannot start the xatlas child process: {error}") from error
        os.close(to_child_read)
        os.close(from_child_write)
        self._to_child, self._from_child = to_child_write, from_child_read
        self._idle = True

    def _stop(self, *, kill: bool) -> None:
        child, self._child = self._child, None
        if child is None:
            return
        os.close(self._to_child)  # end of input: a child at its loop exits by itself
        os.close(self._from_child)
        if kill:
            child.kill()
        try:
            child.wait(timeout=self.release_timeout)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()

    def _wait_idle(self) -> None:
        """The previous job's release finished, or its child is replaced."""
        if self._child is None or self._idle:
            return
        ready, _, _ = select.select([self._from_child], [], [], self.release_timeout)
        if ready:
            try:
                if _receive(self._from_child) == ("idle",):
                    self._idle = True
                    return
            except EOFError:
                pass
        self.restarts += 1
        self._stop(kill=True)

    def run(self, job: str, **arguments):
        """The job's result; its exceptions come back as AtlasProcessError."""
        with self._lock:
            self._wait_idle()
            if self._child is not None and self._child.poll() is not None:
                self._stop(kill=True)  # it died between jobs (killed from outside): start afresh
            if self._child is None:
                self._start()
            try:
                _send(self._to_child, (job, arguments))
                reply = _receive(self._from_child)
            except (EOFError, BrokenPipeError) as error:
                code = self._child.poll()
                self._stop(kill=True)
                raise AtlasProcessError(f"the xatlas child process died (exit status {code}) "
                                        f"during {job}") from error
            except BaseException:
                # interrupted (Ctrl-C while waiting): its reply would answer the next job
                self._stop(kill=True)
                raise
            status, payload, peak = reply
            self.peak_rss_bytes = max(self.peak_rss_bytes, peak)
            if status == "error":
                self._idle = True  # a failed job sends no "idle": nothing of it is left to release
                raise AtlasProcessError(f"{job} failed in the xatlas child process:\n{payload}")
            self._idle = False
            return payload

    def prewarm(self) -> None:
        """Start the child now, without waiting for it: its imports (about 0.3 s) then overlap
        the caller's work before the first job."""
        with self._lock:
            if self._child is None:
                self._start()

    def kill_now(self) -> None:
        """Kill the child without waiting for the job that holds it: from another thread,
        whose run() then fails with AtlasProcessError (an interrupted run_all)."""
        child = self._child
        if child is not None:
            child.kill()

    @property
    def pid(self) -> int | None:
        return None if self._child is None else self._child.pid

    def close(self) -> None:
        with self._lock:
            if self._child is not None and not self._idle:
                self._wait_idle()
            self._stop(kill=False)


_launches: queue.Queue = queue.Queue()


def _launcher() -> None:
    while True:
        argv, options, answer = _launches.get()
        try:
            answer.put(subprocess.Popen(argv, **options))
        except OSError as error:
            answer.put(error)


def _launch(argv, **options) -> subprocess.Popen:
    """Popen from one thread that lives as long as this process: the child asks the kernel to
    kill it when the thread that started it ends (PR_SET_PDEATHSIG follows threads, not
    processes), so a cook on a short-lived thread must not be the one to start it."""
    global _launcher_thread
    with _shared_lock:
        if _launcher_thread is None:
            _launcher_thread = threading.Thread(target=_launcher, name="xatlas-launcher", daemon=True)
            _launcher_thread.start()
    answer: queue.Queue = queue.Queue()
    _launches.put((argv, options, answer))
    child = answer.get()
    if isinstance(child, OSError):
        raise child
    return child


_launcher_thread: threading.Thread | None = None
_shared: AtlasProcess | None = None
_shared_lock = threading.Lock()


def shared() -> AtlasProcess:
    """The process-wide child, started on first use and stopped at exit."""
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = AtlasProcess()
            atexit.register(_shared.close)
        return _shared


def run(job: str, **arguments):
    return shared().run(job, **arguments)


_others: list[AtlasProcess] = []


def pool(count: int) -> list[AtlasProcess]:
    """The shared child and count - 1 more, each started on first use and stopped at exit."""
    with _shared_lock:
        while len(_others) < count - 1:
            _others.append(AtlasProcess())
            atexit.register(_others[-1].close)
    return [shared()] + _others[:count - 1]


def prewarm(count: int = 1) -> None:
    """Start the shared child and count - 1 more without waiting for them (pool)."""
    for child in pool(count):
        child.prewarm()


def run_all(calls: list[tuple[str, dict]], workers: int = 1, processes: list[AtlasProcess] | None = None) -> list:
    """Each call's (job, arguments) result, in order: one after another in the shared child,
    or with `workers` > 1 as many at once, each in a child of its own (xatlas packs on one
    thread; `processes`: those children instead of the pool's). Interrupted, every child
    still working is killed."""
    if workers <= 1 or len(calls) <= 1:
        child = shared() if processes is None else processes[0]
        return [child.run(job, **arguments) for job, arguments in calls]
    from concurrent.futures import ThreadPoolExecutor

    children = (pool(min(workers, len(calls))) if processes is None else processes)[:workers]
    with ThreadPoolExecutor(len(children), thread_name_prefix="xatlas") as executor:
        futures = [executor.submit(children[number % len(children)].run, job, **arguments)
                   for number, (job, arguments) in enumerate(calls)]
        try:
            return [future.result() for future in futures]
        except BaseException:
            for future in futures:
                future.cancel()
            for child in children:
                child.kill_now()
            raise


def peak_rss_bytes() -> int:
    """The largest peak resident size any xatlas child of this process reported."""
    return max([shared().peak_rss_bytes] + [child.peak_rss_bytes for child in _others])


def _serve(fd_in: int, fd_out: int) -> None:
    while True:
        try:
            job, arguments = _receive(fd_in)
        except EOFError:
            return
        module, _, name = job.partition(":")
        try:
            result, release = getattr(importlib.import_module(module), name)(**arguments)
        except Exception:
            _send(fd_out, ("error", traceback.format_exc(), _peak_rss()))
            continue
        _send(fd_out, ("ok", result, _peak_rss()))
        del result, release  # the last references: the atlas is destroyed here (where it can hang)
        _send(fd_out, ("idle",))


def _peak_rss() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _die_with_parent() -> None:
    """A child hung in a release would outlive a cooker killed outright (it never reads the
    end of its input): the kernel ends it instead."""
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: the cooker's close() still ends it


def main() -> None:
    """The child's entry: `python -c "from prt.cook.atlas_process import main; main()" FD_IN FD_OUT`."""
    _die_with_parent()
    _serve(int(sys.argv[1]), int(sys.argv[2]))
