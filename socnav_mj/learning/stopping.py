"""Stopping a long training cleanly: a signal asks, the trainer answers between episodes.

A training killed outright loses everything since its last periodic checkpoint (up to
``train.checkpoint_interval`` episodes). Under ``stop_on_signals()`` SIGINT (Ctrl-C) and
SIGTERM only set a flag; the trainer checks it after every RL episode, writes its
checkpoint there and raises ``TrainingStopped``, so ``--resume`` continues from that very
episode and ends with the same weights as an uninterrupted run. Imitation has no
checkpoint: a stop there ends the run at the next demonstration or epoch. A second signal
to this process while the first is being honoured stops at once, as without the handler;
"second" means one second or more after the first: GNU ``timeout`` sends its signal to
the process and then to its process group (a terminal's Ctrl-C reaches every process of
the group too), so one request can arrive twice within microseconds, and a request a
worker has already heard through its parent's event is not a first signal of its own.

Processes that train for another one (the sweep's workers) share the request through a
``multiprocessing`` event: ``attach(event)``. A child process takes seconds to import
before it can install its own handling, and a signal to the group in that window would
kill it (a validator dying mid-import under Ctrl-C); start children inside
``signals_held()``: they inherit the signals blocked, and ``install_handlers()`` or
``ignore_signals()`` releases them once the child answers them its own way.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Iterator
from typing import Any

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

_requested = threading.Event()
_shared: Any = None  # a multiprocessing Event set by the process that started this one
_signal: int | None = None
_signalled_at: float | None = None  # monotonic time of the first signal this process caught
_announce = False  # say on stderr that a stop was heard (the command line's trainer)
DUPLICATE_WINDOW_S = 1.0  # a repeat sooner than this is the same request delivered twice


class TrainingStopped(Exception):
    """A training stopped on request. ``episode``: the RL episode its checkpoint resumes
    at, or None when it stopped during imitation (nothing to resume)."""

    def __init__(self, episode: int | None, total: int, signum: int | None = None) -> None:
        self.episode, self.total, self.signum = episode, total, signum
        where = (
            "during imitation, before the first checkpoint"
            if episode is None
            else f"at RL episode {episode} of {total}, checkpoint written"
        )
        super().__init__(episode, total, signum)
        self.message = f"stopped {where}"

    def __str__(self) -> str:
        return self.message

    @property
    def exit_status(self) -> int:
        """128 + the signal's number, as a shell reports a process the signal ended."""
        return 128 + (self.signum or signal.SIGINT)


def request_stop(signum: int = signal.SIGINT) -> None:
    """Ask the training in this process (and those attached to its event) to stop."""
    global _signal
    _signal = _signal or int(signum)
    _requested.set()
    if _shared is not None:
        _shared.set()


def stop_requested() -> bool:
    return _requested.is_set() or (_shared is not None and _shared.is_set())


def requested_signal() -> int | None:
    """The signal that asked to stop (None: no signal, or asked through the event)."""
    return _signal


def attach(event: Any) -> None:
    """Share stop requests with the process holding ``event`` (a multiprocessing Event)."""
    global _shared
    _shared = event


def clear() -> None:
    """Forget a request (a new run in the same process starts unstopped)."""
    global _signal, _signalled_at
    _requested.clear()
    _signal = _signalled_at = None
    if _shared is not None:
        _shared.clear()


def _handle(signum: int, frame: Any) -> None:
    global _signalled_at
    now = time.monotonic()
    if _signalled_at is not None:
        if now - _signalled_at < DUPLICATE_WINDOW_S:
            return  # the first request again (to the process and to its group)
        # the second signal: stop now, as without the handler
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    _signalled_at = now
    request_stop(signum)
    if _announce:  # os.write: a print here could interrupt a print of the main code
        os.write(
            2,
            b"\nstop requested: stopping after the current episode or validation, with a "
            b"checkpoint (signal again to stop at once)\n",
        )


def install_handlers() -> None:
    """SIGINT and SIGTERM set the stop flag from now on (a worker process's lifetime); a
    signal held since the process started is answered now."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, _handle)
    _release()


def _release() -> None:
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Block SIGINT and SIGTERM in this thread while it starts child processes: they
    inherit the mask, so a signal to the group during their imports waits (pending, not
    lost) until they install their handling; in this process it arrives after the block.
    Where signal masks do not exist (Windows) it does nothing."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    # multiprocessing starts its resource tracker on the first spawn and unblocks these
    # very signals after it (bpo-33613): have it running first, or the hold is undone
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


@contextlib.contextmanager
def stop_on_signals(*, announce: bool = False) -> Iterator[None]:
    """SIGINT and SIGTERM ask for a stop while the block runs; the previous handlers are
    restored after it. ``announce``: say so on stderr when the first signal arrives (a
    validation can take seconds before the stop shows). Outside the main thread (where
    signals cannot be caught) it does nothing."""
    global _announce
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    install_handlers()
    _announce = announce
    try:
        yield
    finally:
        _announce = False
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def ignore_signals() -> None:
    """For helper processes (samplers, validators): the signal is their parent's to
    answer; they end when its pipe closes. A signal held since the start is dropped."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    _release()
