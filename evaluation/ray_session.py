"""A Ray session for multilift's scale-out: a local instance by default, or a cluster.

``multilift bench --ray``, ``multilift sweep --ray`` and ``multilift train --backend
rllib`` connect through :func:`ray_session`. Ray is imported only here and in the modules
that call it, so ``import multilift`` never loads it; it comes with the optional extra
``pip install 'multilift[distributed]'``.

Every worker gets one thread per pool (numba, OpenMP, MKL): Ray schedules one task per
CPU, and the step kernel of one env is serial, so more threads would only oversubscribe.
"""

from __future__ import annotations

import socket
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: ``--ray`` without an address: start a local Ray instance for this command.
LOCAL = "local"
#: The local instance's object store (bytes): runs and policies are small.
LOCAL_OBJECT_STORE_BYTES = 200 * 2**20
#: Seconds to wait for a cluster's address to answer before giving up.
CONNECT_TIMEOUT_S = 5.0
#: Thread counts every worker process starts with.
WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "MULTILIFT_THREADS": "1,1"}


def import_ray(rllib: bool = False) -> Any:
    """The ``ray`` module (RLlib loaded too if asked), or an error saying what to install.

    Raises:
        RuntimeError: if Ray, or RLlib and its dependencies, are not installed.
    """
    hint = "pip install 'multilift[distributed]' (Ray Tune and RLlib)"
    try:
        import ray

        if rllib:
            import ray.rllib  # noqa: F401  (needs dm-tree, lz4, ormsgpack, torch)
    except ImportError as err:
        raise RuntimeError(f"{err}: {hint}") from err
    if getattr(ray, "__file__", None) is None:  # a folder named ray (Ray's /tmp/ray), no Ray
        raise RuntimeError(f"'ray' found only as the folder {list(ray.__path__)}, not the "
                           f"package: {hint}")
    return ray


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, within seconds, a ``HOST:PORT`` (or ``ray://HOST:PORT``) nobody listens at.

    ``ray.init`` itself retries an unreachable address for minutes. ``auto`` and other
    addresses without a port are left to Ray.

    Raises:
        RuntimeError: naming the address, if no connection opens within ``timeout_s``.
    """
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise RuntimeError(f"--ray {address}: cannot reach the Ray cluster "
                           f"({err.strerror or err}); start one with `ray start --head`, "
                           "or leave the address out for a local instance") from None


@contextmanager
def ray_session(address: str | None = LOCAL, num_cpus: int | None = None) -> Iterator[Any]:
    """Connect to Ray for the duration of a ``with`` block; yield the ``ray`` module.

    An already initialised Ray (a script's or a test's own ``ray.init``) is used as it is
    and left running; a session this function started is shut down at the end.

    Args:
        address: ``"local"`` (or ``None``) starts a local instance; otherwise a cluster
            address as ``ray.init`` takes it: ``auto`` (the cluster this machine joined
            with ``ray start``), ``HOST:PORT`` or ``ray://HOST:PORT`` (Ray Client).
        num_cpus: CPUs of a local instance (default: every core); ignored for a cluster.

    Raises:
        RuntimeError: if Ray is missing or the cluster cannot be reached.
        ValueError: for ``num_cpus`` < 1 or a blank address.
    """
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    if address is not None and not address.strip():
        raise ValueError("--ray ADDRESS is blank; give auto, HOST:PORT, ray://HOST:PORT or "
                         "nothing (a local instance)")
    if num_cpus is not None and num_cpus < 1:
        raise ValueError(f"num_cpus={num_cpus} must be >= 1")
    runtime_env = {"env_vars": dict(WORKER_ENV)}
    if address in (None, LOCAL):
        # address="local": a new instance, even where this machine runs a cluster
        # (plain ray.init() would join that one and refuse num_cpus).
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False,
                 runtime_env=runtime_env, object_store_memory=LOCAL_OBJECT_STORE_BYTES,
                 log_to_driver=False)
    else:
        check_reachable(address)
        try:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False)
        except (ConnectionError, TimeoutError) as err:
            raise RuntimeError(f"--ray {address}: cannot reach the Ray cluster ({err}); "
                               "start one with `ray start --head` or leave the address "
                               "out") from None
    try:
        yield ray
    finally:
        ray.shutdown()
