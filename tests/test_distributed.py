"""Baking on a Dask cluster (prt-cook --scheduler, prt.cook.distributed) gives the bundle a
local cook gives, bit for bit: on a LocalCluster of 2 workers, when a worker is killed
while it bakes a page (the scheduler reruns its task elsewhere), and when a cook stopped
part-way is finished on the cluster (only the pages not yet cached are sent); a scheduler
that cannot be reached is a one-line error and exit status 1 within seconds."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from cook_cli import assert_one_line_error, run_cook
from prt.cook import cook

distributed = pytest.importorskip("distributed")

# Three pages of 64 x 64 (tests/test_unwrap.py has the same scene); rays make each page's bake
# take long enough (about a second on one thread) for a worker to be killed in the middle.
SCENE = ('[lightmap]\ntexels_per_metre = 8\nmax_page_size = 64\n'
         '[visibility]\norder = 3\npca_components = 4\nrays_per_texel = {rays}\n'
         '[[materials]]\nname = "m"\n[[meshes]]\nprimitive = "plane"\nsize = [12.0, 12.0]\n'
         '[[meshes]]\nprimitive = "box"\nsize = [3.0, 3.0, 3.0]\ntranslation = [0.0, 1.5, 0.0]\n')


def scene(tmp_path, rays=16):
    manifest = tmp_path / "scene.toml"
    manifest.write_text(SCENE.format(rays=rays))
    return manifest


def test_a_local_cluster_cooks_the_same_bundle(tmp_path):
    manifest = scene(tmp_path)
    local = cook(manifest, tmp_path / "local.prtb", cache_dir=tmp_path / "cache-local")
    assert local.pages == 3
    cook(manifest, tmp_path / "cluster.prtb", cache_dir=tmp_path / "cache-cluster", scheduler="local:2")
    assert (tmp_path / "cluster.prtb").read_bytes() == (tmp_path / "local.prtb").read_bytes()


def test_a_cluster_finishes_a_stopped_cook_with_the_pages_left(tmp_path, monkeypatch):
    """Each page the cluster sends back goes to the stage cache as it arrives: a cook that
    stopped after its first page, run again on the cluster, sends only the others."""
    from prt.cook import distributed as cook_distributed

    manifest = scene(tmp_path)
    cook(manifest, tmp_path / "local.prtb", cache_dir=tmp_path / "cache-local")
    bake_page = cook_distributed.bake_page

    def stop_at_the_second_page(scene, settings, page, progress, samples, **options):
        if page == 1:
            raise KeyboardInterrupt
        return bake_page(scene, settings, page, progress, samples, **options)

    monkeypatch.setattr(cook_distributed, "bake_page", stop_at_the_second_page)
    with pytest.raises(KeyboardInterrupt):
        cook(manifest, tmp_path / "cluster.prtb", cache_dir=tmp_path / "cache")
    monkeypatch.undo()  # the workers bake with the real call
    sent = []
    bake_pages = cook_distributed.bake_pages
    monkeypatch.setattr(cook_distributed, "bake_pages",
                        lambda address, scene, settings, pages, *rest, **options:
                        (sent.append(list(pages)), bake_pages(address, scene, settings, pages, *rest, **options))[1])
    cook(manifest, tmp_path / "cluster.prtb", cache_dir=tmp_path / "cache", scheduler="local:2")
    assert sent == [[1, 2]]
    assert (tmp_path / "cluster.prtb").read_bytes() == (tmp_path / "local.prtb").read_bytes()


@pytest.mark.slow
def test_a_worker_killed_mid_bake_has_its_page_baked_again(tmp_path):
    manifest = scene(tmp_path, rays=2048)
    cook(manifest, tmp_path / "local.prtb", cache_dir=tmp_path / "cache-local")
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None) as cluster,
          distributed.Client(cluster) as watcher):
        killed = []

        def kill_a_busy_worker():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and not killed:
                busy = [worker for worker, tasks in watcher.processing().items()
                        if any(str(task).startswith("prt-bake-") for task in tasks)]
                if busy:
                    time.sleep(0.3)  # inside the bake
                    pid = watcher.run(os.getpid, workers=[busy[0]])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                time.sleep(0.05)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        summary = cook(manifest, tmp_path / "cluster.prtb", cache_dir=tmp_path / "cache-cluster",
                       scheduler=cluster.scheduler_address)
        killer.join()
    assert killed and summary.pages == 3
    assert (tmp_path / "cluster.prtb").read_bytes() == (tmp_path / "local.prtb").read_bytes()


def test_an_unreachable_scheduler_is_a_one_line_error(tmp_path):
    manifest = scene(tmp_path)
    start = time.monotonic()
    completed = run_cook(manifest, "-o", tmp_path / "out.prtb", "--scheduler", "tcp://127.0.0.1:9")
    assert time.monotonic() - start < 30
    assert_one_line_error(completed, "tcp://127.0.0.1:9", "cannot reach the Dask scheduler")
    assert not (tmp_path / "out.prtb").exists()


def test_a_bad_local_worker_count_is_refused(tmp_path):
    completed = run_cook(scene(tmp_path), "-o", tmp_path / "out.prtb", "--scheduler", "local:zero")
    assert_one_line_error(completed, "local:N needs a worker count")
