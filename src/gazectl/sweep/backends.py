"""Where a sweep's batches run: this process, a local process pool, or a Ray cluster.

Each backend takes batches of :class:`~gazectl.sweep.spec.RunSpec` and yields, as each batch
finishes (in any order), its :class:`~gazectl.sweep.runner.RunRow` s. A run's row depends only on
its RunSpec (the simulator is deterministic and each run carries its own seed), so every backend
gives the same rows, bit for bit.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import socket
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

from .runner import RunRow
from .spec import RunSpec

__all__ = ["BACKENDS", "Runner", "run_batch", "check_ray_address", "execute", "RAY_CONNECT_TIMEOUT"]

#: The backends by name.
BACKENDS: Tuple[str, ...] = ("local", "ray")
#: How long a Ray address may take to accept a TCP connection before we give up [s].
RAY_CONNECT_TIMEOUT: float = 3.0
#: Batches kept in flight per worker (enough to hide the hand-over, few enough to stop quickly).
IN_FLIGHT_PER_WORKER: int = 2

Runner = Callable[[RunSpec], RunRow]


def run_batch(runner: Runner, batch: Sequence[RunSpec]) -> List[RunRow]:
    """Runs a batch in order (the unit of work every backend ships)."""
    return [runner(r) for r in batch]


def _serial(runner: Runner, batches: Sequence[Sequence[RunSpec]]) -> Iterator[List[RunRow]]:
    for b in batches:
        yield run_batch(runner, b)


def _context() -> Any:
    """Workers forked from a fork server with the simulator already imported: no threads or locks
    inherited from this process (a progress bar's, Ray's), and after the first pool a worker
    starts in milliseconds instead of re-importing numpy, Pinocchio and gazectl. Where there is
    no fork server (not POSIX), fresh interpreters (spawn)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["gazectl.sweep.runner", "gazectl.simulate", "gazectl.metrics", "gazectl._sim"])
    return ctx


def _pool(runner: Runner, batches: Sequence[Sequence[RunSpec]], workers: int) -> Iterator[List[RunRow]]:
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=_context())
    pending: Dict[cf.Future, int] = {}
    it = iter(batches)
    try:
        def submit() -> None:
            while len(pending) < workers * IN_FLIGHT_PER_WORKER:
                b = next(it, None)
                if b is None:
                    return
                pending[ex.submit(run_batch, runner, b)] = 1

        submit()
        while pending:
            done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
            for f in done:
                del pending[f]
                yield f.result()  # re-raises a worker's KeyboardInterrupt here
            submit()
    finally:
        for f in pending:
            f.cancel()
        ex.shutdown(wait=True, cancel_futures=True)


def check_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT, handshake: bool = True) -> None:
    """Checks that a Ray address (``host:port`` or ``ray://host:port``) answers, in seconds, before
    ``ray.init`` (which retries for a long time): it must accept a TCP connection within
    ``timeout`` [s], then (``handshake``) a Ray driver in a child process must connect to it within
    :data:`RAY_HANDSHAKE_TIMEOUT` [s] (a port that accepts connections need not be Ray's: a proxy,
    another service).

    Raises:
        ValueError: a malformed address. ConnectionError: nothing answers there, or not Ray.
    """
    if address == "auto":
        return
    hostport = address[len("ray://"):] if address.startswith("ray://") else address
    host, sep, port_text = hostport.rpartition(":")
    if not sep or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise ValueError(f"--address must be 'host:port', 'ray://host:port' or 'auto', got {address!r}")
    try:
        with socket.create_connection((host.strip("[]"), int(port_text)), timeout=timeout):
            pass
    except OSError as e:
        raise ConnectionError(f"the Ray address {address!r} does not answer (no TCP connection within {timeout:g} s: "
                              f"{e}); start a cluster there with 'ray start --head' or give another --address") \
            from None
    if handshake:
        _ray_handshake(address)


#: How long a Ray driver may take to connect to a cluster's address in the reachability check [s].
RAY_HANDSHAKE_TIMEOUT: float = 6.0
_HANDSHAKE = "import sys, ray; ray.init(address=sys.argv[1], log_to_driver=False, logging_level='ERROR'); ray.shutdown()"


def _ray_handshake(address: str) -> None:
    """Connects a throw-away Ray driver (a child process, so a hung connect can be killed)."""
    import subprocess
    import sys

    try:
        proc = subprocess.run([sys.executable, "-c", _HANDSHAKE, address], capture_output=True, text=True,
                              timeout=RAY_HANDSHAKE_TIMEOUT)
    except subprocess.TimeoutExpired:
        raise ConnectionError(f"the Ray address {address!r} does not answer as a Ray cluster (a driver could not "
                              f"connect within {RAY_HANDSHAKE_TIMEOUT:g} s); check --address ('ray start --head' "
                              f"prints it)") from None
    if proc.returncode != 0:
        last = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()][-1:] or ["(no message)"]
        raise ConnectionError(f"the Ray address {address!r} does not answer as a Ray cluster: {last[0]}")


def _ray(runner: Runner, batches: Sequence[Sequence[RunSpec]], workers: int,
         address: Optional[str]) -> Iterator[List[RunRow]]:
    try:
        import ray
    except ModuleNotFoundError:  # pragma: no cover - depends on the install
        raise ModuleNotFoundError("--backend ray needs ray: pip install 'gazectl[sweep]'") from None
    started = False
    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        task = ray.remote(num_cpus=1)(run_batch)
        runner_ref = ray.put(runner)
        limit = max(1, int(ray.available_resources().get("CPU", workers))) * IN_FLIGHT_PER_WORKER
        it = iter(batches)
        pending: List[Any] = []
        try:
            while True:
                while len(pending) < limit:
                    b = next(it, None)
                    if b is None:
                        break
                    pending.append(task.remote(runner_ref, list(b)))
                if not pending:
                    break
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()


def execute(runner: Runner, batches: Sequence[Sequence[RunSpec]], backend: str = "local", workers: int = 1,
            address: Optional[str] = None) -> Iterator[List[RunRow]]:
    """Yields each batch's rows as it finishes.

    Args:
        backend: ``"local"`` (``workers`` = 1: this process; more: a process pool) or ``"ray"``
            (an existing ``ray.init`` if there is one; else ``address``, or a local Ray with
            ``workers`` CPUs).
        workers: processes (local) or CPUs of a local Ray (>= 1).
        address: a Ray cluster (``host:port``, ``ray://host:port``, ``auto``); ray only.
    """
    if backend == "local":
        if address is not None:
            raise ValueError("address applies to backend 'ray' only")
        return _serial(runner, batches) if workers == 1 else _pool(runner, batches, workers)
    if backend == "ray":
        return _ray(runner, batches, workers, address)
    raise ValueError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
