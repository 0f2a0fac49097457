"""python/drape_dask on a LocalCluster: the merged summary.csv equals a local `drape survey`
byte for byte, also when a worker process is killed mid-run; a task of another drape
version is refused. A small survey (2 seeds, 2 sampling modes, 400 m) keeps it to seconds."""
import json
import os
import pathlib
import signal
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "reference" / "interop"))
sys.path.insert(0, str(ROOT / "python" / "drape_dask"))

from common import drape_binary  # noqa: E402

import drape_dask  # noqa: E402
from distributed import Client, LocalCluster  # noqa: E402


def survey_args(fmu_dir, out):
    return ["--seeds", "2", "--track-length", "400", "--sampling", "interval_mean,stencil_matched",
            "--pareto-lambdas", "1e6,1e8", "--fmu-dir", str(fmu_dir), "--system", str(ROOT / "systems" / "auv_survey.ssd"),
            "-o", str(out)]


@pytest.fixture(scope="module")
def local_csv(fmu_dir, tmp_path_factory):
    """summary.csv of the same survey run by `drape survey` itself."""
    out = tmp_path_factory.mktemp("local")
    subprocess.run([str(drape_binary()), "survey", *survey_args(fmu_dir, out), "--quiet",
                    "--no-figures"], check=True, capture_output=True)
    return (out / "magma_chamber" / "summary.csv").read_bytes()


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def options(fmu_dir, tmp_path, **kw):
    return drape_dask.Options(drape=str(drape_binary()),
                              survey_args=survey_args(fmu_dir, tmp_path / "out"),
                              work=tmp_path / "work", worker_fmu_dirs=[str(fmu_dir)],
                              scratch=str(tmp_path), **kw)


def merged_csv(tmp_path):
    return (tmp_path / "out" / "magma_chamber" / "summary.csv").read_bytes()


def test_local_cluster_equals_the_local_survey(fmu_dir, tmp_path, local_csv, client):
    seen = []
    drape_dask.run(client, options(fmu_dir, tmp_path, chunk=5), on_progress=seen.append)
    assert merged_csv(tmp_path) == local_csv
    assert len(list((tmp_path / "work" / "part").glob("*.json"))) == 36
    # progress after every chunk: 32 runs of the tables and 4 of the Pareto sweep (2 λ × 2
    # seeds) in chunks of 5 (the short one may end first)
    assert [p.chunks_done for p in seen] == list(range(1, 9))
    runs = [p.runs_done for p in seen]
    assert runs == sorted(runs) and runs[-1] == 36 and seen[-1].chunks == 8


def test_one_drape_per_worker_serves_every_chunk(fmu_dir, tmp_path, local_csv, client):
    """18 chunks on 2 workers, but one `drape task --serve` per worker: the chunks pay no
    drape start. Without serving (--no-serve) every chunk has its own drape, same result."""
    import psutil  # a dependency of distributed

    workers = list(client.run(os.getpid).values())
    seen = set()

    def drapes(_):
        for w in workers:
            seen.update(c.pid for c in psutil.Process(w).children()
                        if "task" in c.cmdline() and "--serve" in c.cmdline())

    drape_dask.run(client, options(fmu_dir, tmp_path, chunk=2), on_progress=drapes)
    assert merged_csv(tmp_path) == local_csv
    assert 1 <= len(seen) <= 2, seen
    # the plugin is gone after the run, and its drape children with it
    assert not any(c.name() == "drape" for w in workers for c in psutil.Process(w).children())
    (tmp_path / "x").mkdir()
    drape_dask.run(client, options(fmu_dir, tmp_path / "x", chunk=9, serve=False),
                   on_progress=None)
    assert merged_csv(tmp_path / "x") == local_csv


def test_a_killed_worker_still_gives_the_same_merge(fmu_dir, tmp_path, local_csv, client):
    """SIGKILL one worker process while chunks run on both: Dask reschedules its chunk on the
    other (or the restarted) worker and the merge is still byte-identical."""
    pids = client.run(os.getpid)
    killed = {}

    def kill_once(p):
        if killed:
            return
        # a worker that holds a chunk right now
        busy = [a for a, tasks in client.processing().items() if tasks and a in pids]
        assert busy, "no chunk in flight to kill"
        killed["pid"] = pids[busy[0]]
        os.kill(killed["pid"], signal.SIGKILL)

    # Chunks of 2: the kill lands after the first chunk, with chunks running on both workers.
    drape_dask.run(client, options(fmu_dir, tmp_path, chunk=2), on_progress=kill_once)
    assert killed
    with pytest.raises(ProcessLookupError):
        os.kill(killed["pid"], 0)
    assert merged_csv(tmp_path) == local_csv
    client.wait_for_workers(2, timeout=60)


def test_a_task_of_another_version_is_refused(fmu_dir, tmp_path, client):
    tasks = tmp_path / "tasks.jsonl"
    out = tmp_path / "out"
    subprocess.run([str(drape_binary()), "survey", *survey_args(fmu_dir, out), "--plan",
                    str(tasks)], check=True, capture_output=True)
    lines = tasks.read_text().splitlines()
    t = json.loads(lines[0])
    planned = t["drape_version"]
    t["drape_version"] = "0.0.0-other"
    lines[0] = json.dumps(t)
    tasks.write_text("\n".join(lines) + "\n")
    opt = options(fmu_dir, tmp_path, chunk=36, retries=0, plan_file=tasks)
    with pytest.raises(drape_dask.DrapeError) as e:
        drape_dask.run(client, opt, on_progress=None)
    msg = str(e.value)
    assert t["id"] in msg and "drape 0.0.0-other" in msg and planned in msg, msg
    assert not (out / "magma_chamber").exists()


def test_the_cli_runs_a_study_and_resumes_what_is_missing(fmu_dir, tmp_path):
    """`python -m drape_dask study …` (its own LocalCluster, drape's --quiet passed through):
    the sweep CSVs equal a local `drape study`; with --resume only the runs whose per-run file
    is gone run again."""
    drape = str(drape_binary())
    args = ["--seeds", "2", "--max-values", "1", "--track-length", "400", "--sweeps",
            "timing_offset", "--fmu-dir", str(fmu_dir), "--system",
            str(ROOT / "systems" / "auv_survey.ssd"), "--quiet"]
    subprocess.run([drape, "study", *args, "-o", str(tmp_path / "local")], check=True,
                   capture_output=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python" / "drape_dask"))
    cli = [sys.executable, "-m", "drape_dask", "study", "--drape", drape, "--workers", "1",
           "--chunk", "2", "--work", str(tmp_path / "work"), "--worker-fmu-dir", str(fmu_dir),
           "--scratch", str(tmp_path), *args, "-o", str(tmp_path / "dask")]
    r = subprocess.run(cli, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    csv = "magma_chamber/study/timing_offset.csv"
    assert (tmp_path / "dask" / csv).read_bytes() == (tmp_path / "local" / csv).read_bytes()
    files = sorted((tmp_path / "work" / "part").glob("*.json"))
    assert len(files) == 8
    for f in files[:2]:
        f.unlink()
    r = subprocess.run([*cli, "--resume"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "2/2 runs (1/1 chunks)" in r.stderr, r.stderr
    assert (tmp_path / "dask" / csv).read_bytes() == (tmp_path / "local" / csv).read_bytes()


def _plan(fmu_dir, tmp_path):
    """A two-run plan (constant depth, estimator on and off, one seed) and its lines."""
    tasks = tmp_path / "tasks.jsonl"
    args = ["--seeds", "1", "--track-length", "400", "--sampling", "interval_mean",
            "--planners", "constant_depth", "--pareto-lambdas", "", "--fmu-dir", str(fmu_dir),
            "--system", str(ROOT / "systems" / "auv_survey.ssd"), "-o", str(tmp_path / "out")]
    subprocess.run([str(drape_binary()), "survey", *args, "--plan", str(tasks)], check=True,
                   capture_output=True)
    return tasks, args, tasks.read_text().splitlines()


@pytest.mark.parametrize("hostile", ["../../x", "/tmp/drape-dask-abs", ".hidden", "a/b"])
def test_a_task_id_that_is_not_a_file_name_is_refused_before_anything_runs(fmu_dir, tmp_path,
                                                                          hostile):
    """A task `id` of `../../x` or an absolute path named a per-run file outside the part
    directory. The runner refuses it before it submits anything (so no client is needed
    here), and drape itself refuses it on a worker; nothing is written outside."""
    tasks, args, lines = _plan(fmu_dir, tmp_path)
    t = json.loads(lines[0])
    t["id"] = hostile
    lines[0] = json.dumps(t)
    tasks.write_text("\n".join(lines) + "\n")
    work = tmp_path / "deep" / "er" / "work"
    opt = drape_dask.Options(drape=str(drape_binary()), survey_args=args, work=work,
                             worker_fmu_dirs=[str(fmu_dir)], scratch=str(tmp_path),
                             plan_file=tasks)
    with pytest.raises(drape_dask.DrapeError) as e:
        drape_dask.run(None, opt, on_progress=None)
    assert repr(hostile) in str(e.value) and "not a plain file name" in str(e.value), e.value
    # drape on the worker: the same refusal, from `drape task -`.
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    with pytest.raises(drape_dask.DrapeError) as e:
        drape_dask.run_chunk(str(drape_binary()), [lines[0]], [str(fmu_dir)],
                             scratch=str(scratch))
    assert "not a plain file name" in str(e.value), e.value
    assert not (tmp_path / "deep" / "x.json").exists()
    assert not pathlib.Path("/tmp/drape-dask-abs.json").exists()
    assert list(scratch.iterdir()) == [], "the chunk's scratch directory is removed"
    assert not list((work / "part").glob("*")), "no per-run file written"


def test_file_names_from_a_worker_are_plain_per_run_file_names():
    """The names drape answers with are joined to the part directory only if they are
    `<id>.json` for a plain id."""
    from drape_dask.core import run_file_name

    assert run_file_name("00001-case_0_x.json") == "00001-case_0_x.json"
    for bad in ["../x.json", "/tmp/x.json", "a/b.json", ".x.json", "x.txt", "", "x.json/.."]:
        with pytest.raises(drape_dask.DrapeError):
            run_file_name(bad)


def test_a_fifo_or_device_as_the_plan_file_is_refused_not_waited_on(tmp_path):
    """`--plan FIFO` would block in open(); `/dev/zero` would read until memory runs out.
    Both are refused by kind before anything opens them (in a child, so a regression fails
    by timeout instead of hanging the suite)."""
    fifo = tmp_path / "tasks.jsonl"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.jsonl"
    zero.symlink_to("/dev/zero")
    code = ("import sys, drape_dask\n"
            "try:\n    drape_dask.read_tasks(sys.argv[1])\nexcept drape_dask.DrapeError as e:\n"
            "    print(e)\nelse:\n    sys.exit('read')\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python" / "drape_dask"))
    for p in (fifo, zero):
        r = subprocess.run([sys.executable, "-c", code, str(p)], capture_output=True, text=True,
                           env=env, timeout=60)
        assert r.returncode == 0, r.stderr
        assert str(p) in r.stdout and "not a regular file" in r.stdout, r.stdout


def ridge_csv(path, length=1200.0):
    """A ridge profile (x, depth): 2000 m ± 30 m, wavelength 600 m, every 5 m (the Rust
    tests' `ridge_csv`)."""
    import math

    rows = ["x,depth"]
    for k in range(int(length / 5.0) + 1):
        x = k * 5.0
        rows.append(f"{x!r},{2000.0 + 30.0 * math.sin(2.0 * math.pi * x / 600.0)!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_the_cli_runs_a_plan_s_check_as_the_local_check(fmu_dir, tmp_path):
    """`python -m drape_dask plan MAP --check …` (its own LocalCluster): drape plan --plan
    writes the check's 6 runs (3 planners × 2 seeds) as tasks, the workers run them, drape plan
    --merge writes check.csv and plan.md byte for byte as a local `drape plan --check` with
    the same arguments (run in another directory, so `-o out` is the same argument)."""
    drape = str(drape_binary())
    ridge = ridge_csv(tmp_path / "ridge.csv")
    args = [str(ridge), "--line", "0,0:1200,0", "--check", "--seeds", "2", "--detail-rms", "1",
            "--fmu-dir", str(fmu_dir), "--system", str(ROOT / "systems" / "auv_survey.ssd"),
            "-o", "out"]
    local, dask = tmp_path / "local", tmp_path / "dask"
    local.mkdir()
    dask.mkdir()
    r = subprocess.run([drape, "plan", *args], cwd=local, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python" / "drape_dask"))
    cli = [sys.executable, "-m", "drape_dask", "plan", "--drape", drape, "--workers", "2",
           "--chunk", "2", "--work", str(tmp_path / "work"), "--worker-fmu-dir", str(fmu_dir),
           "--scratch", str(tmp_path), *args]
    r = subprocess.run(cli, cwd=dask, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "6/6 runs (3/3 chunks)" in r.stderr, r.stderr
    assert len(list((tmp_path / "work" / "part").glob("*.json"))) == 6
    for f in ("check.csv", "plan.md"):
        assert (dask / "out" / f).read_bytes() == (local / "out" / f).read_bytes(), f
    check = (dask / "out" / "check.csv").read_text()
    assert check.count("\noptimal,") == 2 and "# seeds: 1..3" in check, check
    # A plan's check merges every run or none: --partial is refused before anything runs.
    r = subprocess.run([*cli, "--partial"], cwd=dask, capture_output=True, text=True, env=env)
    assert r.returncode == 1 and "--partial" in r.stderr and "--resume" in r.stderr, r.stderr
