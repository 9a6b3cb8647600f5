"""Baking lightmap pages on a Dask distributed cluster (`prt-cook --scheduler`;
docs/distributed.md).

A page is the unit of work: one task per lightmap page, each the same `bake_visibility`
call a local cook makes for that page, so the bundle is bit-identical to a local cook
whatever the cluster. The scene's arrays travel to every worker once (`Client.scatter`
with broadcast), and each worker builds its Embree scene from them once, for all of its
tasks of that cook; each task sends back its page's coefficients and validity. A worker
lost mid-task (killed, out of memory, its machine gone) has its tasks rerun on another by
the scheduler (distributed's `allowed-failures`, 3 by default)."""

from __future__ import annotations

import logging
import os
import uuid

from .errors import CookError

CONNECT_SECONDS = 5  # an unreachable scheduler is an error after this long


def open_cluster(address: str):
    """(client, cluster or None) for `address`: "local:N" starts a LocalCluster of N worker
    processes on this machine (for tests and for trying the flag); anything else is a
    scheduler address distributed accepts (tcp://HOST:PORT)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise CookError(f"--scheduler {address}: needs the 'distributed' package "
                        "(pip install 'prt[distributed]')") from None
    if address.startswith("local:"):
        check_scheduler(address)
        cluster = LocalCluster(n_workers=int(address.partition(":")[2]), threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        return Client(address, timeout=CONNECT_SECONDS), None
    except (OSError, TimeoutError, ValueError) as error:
        raise CookError(f"--scheduler {address}: cannot reach the Dask scheduler ({error})") from None


def check_scheduler(address: str) -> None:
    """Refuse a bad address or an unreachable scheduler before the cook starts (CookError,
    within CONNECT_SECONDS); "local:N" is only checked for its form."""
    if address.startswith("local:"):
        count = address.partition(":")[2]
        if not count.isdigit() or not 1 <= int(count) <= 64:
            raise CookError(f"--scheduler {address}: local:N needs a worker count N in 1..64")
        return
    client, _ = open_cluster(address)
    client.close()


def prebuilt_scene(scene: dict, settings: dict):
    """The Embree scene of `scene`'s positions and indices, built once for the pages that
    trace it (prt.baker.PrebuiltScene)."""
    from ..baker import PrebuiltScene

    return PrebuiltScene(scene["positions"], scene["indices"], embree_config=settings.get("embree_config", ""))


# what the indirect bake starts from: each texel's sample and the bake's chart of each texel
# (its gutter texels' too, for the transfer's own dilation)
SAMPLE_ARRAYS = ("sample_positions", "sample_normals", "charts")


def bake_page(scene: dict, settings: dict, page: int, progress=None, samples: bool = False, prebuilt=None) -> dict:
    """One page's bake: coefficients, validity and statistics (not the debug arrays; with
    `samples`, also the SAMPLE_ARRAYS the indirect bake starts from). The
    local cook and the Dask workers both bake through this call, which is why their
    bundles are the same bytes. `prebuilt`: the scene's PrebuiltScene, when several pages
    trace it (None: the bake builds its own)."""
    from ..baker import bake_visibility

    paging = {} if scene["triangle_pages"] is None else {"triangle_pages": scene["triangle_pages"], "page": page}
    result = bake_visibility(scene["positions"], scene["normals"], scene["uv1"], scene["indices"], **settings,
                             **paging, progress=progress, scene=prebuilt)
    kept = SAMPLE_ARRAYS if samples else ()
    return {"coefficients": result["coefficients"], "validity": result["validity"], "stats": result["stats"],
            **{name: result[name] for name in kept}}


_worker_scene = None  # (positions, indices, settings, PrebuiltScene) of the worker's latest scene


def _bake_page_on_worker(scene: dict, settings: dict, page: int, samples: bool) -> dict:
    """A cluster task: bake_page with the worker's Embree scene of `scene`, built by its first
    task and kept for the rest (the scattered arrays are the same objects in every task on
    that worker; the bake checks them against the scene's own copy too). The scene of the
    worker's last cook stays until another replaces it."""
    global _worker_scene
    held = _worker_scene
    if held is None or held[0] is not scene["positions"] or held[1] is not scene["indices"] or held[2] != settings:
        _worker_scene = None  # the old scene goes before the new one is built
        del held
        held = _worker_scene = (scene["positions"], scene["indices"], settings, prebuilt_scene(scene, settings))
    return bake_page(scene, settings, page, None, samples, prebuilt=held[3])


def bake_pages(address: str, scene: dict, settings: dict, pages, done, cancel=None, samples: bool = False) -> None:
    """The bake of each page in `pages` (page numbers) on the cluster at `address`:
    `done(page, result)` is called with each page's result as it comes back, in whatever
    order the workers finish, and the cluster lets go of it then, so the client holds one
    page's result at a time. `cancel()` may raise to stop (the tasks are cancelled)."""
    from distributed import as_completed

    client, cluster = open_cluster(address)
    futures = []
    try:
        if address.startswith("local:"):
            # the workers share this machine's cores
            settings = {**settings, "threads": max((os.cpu_count() or 1) // len(client.scheduler_info()["workers"]), 1)}
        shared = client.scatter(scene, broadcast=True)
        token = uuid.uuid4().hex  # task keys unique to this cook on a shared cluster
        futures = [client.submit(_bake_page_on_worker, shared, settings, page, samples,
                                 key=f"prt-bake-{token}-page-{page}", pure=False)
                   for page in pages]
        numbers = {future.key: page for page, future in zip(pages, futures)}
        for future in as_completed(futures):
            if cancel is not None:
                cancel()
            result = future.result()  # raises the worker's exception here
            future.release()
            done(numbers[future.key], result)
            del result
    finally:
        if futures:
            client.cancel(futures)
        client.close()
        if cluster is not None:
            cluster.close()
