"""The same jobs on a real ``dask.distributed.LocalCluster``, started here on
loopback, give the same images as one process; and ``renderer batch --scheduler``."""

from __future__ import annotations

import pytest

from test_batch import SCENES, run, write_jobs

distributed = pytest.importorskip("distributed")


def jobs_for(folder):
    return [{"scene": str(SCENES / "teapot_room.txt"), "size": [64, 48], "samples": 4,
             "path": {"kind": "orbit", "frames": 4}, "output": str(folder / "t_{frame}.png")},
            {"scene": str(SCENES / "spheres.txt"), "size": [64, 48], "outputs": ["color", "depth"],
             "output": str(folder / "s.png")},
            {"scene": "batch_scenes:markers", "scene_args": {"offset": 0.5}, "size": [40, 40],
             "path": {"kind": "random", "views": 3, "seed": 1}, "output": str(folder / "m_{frame}.png")},
            {"scene": "nowhere.txt", "output": str(folder / "n.png")}]


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    # Threads in this process (processes=False) on loopback TCP, so a CLI started by a
    # test can connect to it too; two workers of one thread each.
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=None) as c:
        yield c


def test_dask_cluster_gives_the_same_images_as_one_process(gl_available, tmp_path, cluster):
    from distributed import Client

    from renderer.render.batch import render_many, renderers_made

    local = render_many(jobs_for(tmp_path / "local"), workers=1)
    made = renderers_made()
    with Client(cluster) as client:
        remote = render_many(jobs_for(tmp_path / "dask"), client.get_executor())
    # The workers (threads of this process) kept their renderers between tasks: at most
    # one per worker and image size (two sizes here) for the 8 frames.
    assert renderers_made() - made <= 4
    assert [(r.job, r.frame, r.status) for r in remote] == [(r.job, r.frame, r.status) for r in local]
    assert remote.done == 8 and remote.failed == 1 and "not found" in remote.failures()[0].error
    for a, b in zip(local, remote):
        for kind, path in a.files.items():
            assert open(path, "rb").read() == open(b.files[kind], "rb").read(), (a.job, a.frame, kind)


def test_batch_cli_on_a_scheduler(gl_available, tmp_path, cluster):
    jobs = write_jobs(tmp_path / "jobs.jsonl", jobs_for(tmp_path / "out")[:2])
    res = run("batch", jobs, "--scheduler", cluster.scheduler_address)
    assert res.returncode == 0, res.stderr
    assert "renderer batch: 5 done, 0 skipped, 0 failed" in res.stdout and "2 workers" in res.stdout
    res = run("batch", jobs, "--scheduler", cluster.scheduler_address)
    assert "0 done, 5 skipped" in res.stdout


def test_a_scheduler_that_is_not_there_is_a_renderer_error():
    from renderer import RendererError
    from renderer.render.batch import connect_scheduler

    with pytest.raises(RendererError, match="cannot connect to the Dask scheduler at tcp://127.0.0.1:9"):
        connect_scheduler("tcp://127.0.0.1:9", timeout=0.25)  # nothing listens: refused at once, retried until then
