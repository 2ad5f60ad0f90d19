"""usv_tools.batch on real dask.distributed clusters (two worker processes, no mocks).

* by_value ships a job function to a ``dask worker`` that cannot import its module;
* two LocalClusters at once do not race for a port and listen on loopback only;
* usv_bench's plan jobs on a LocalCluster give exactly the serial results, in job order, and
  really ran in the two worker processes; a plan job refuses a scenario file whose bytes
  differ from the client's;
* a job that raises once, and one whose worker process dies once, are reported and retried,
  and every result is kept;
* a job that always raises ends as a failure after its retries while the others' results are
  kept (on a cluster and serially);
* bench_closed_loop's command lists failed runs and exits 1;
* the numeric core does not import dask, and a serial batch does not either.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from usv_interfaces_py.scenario import ScenarioError, load_scenario
from usv_tools import batch
from usv_tools.bench import PlanJob, plan_job, scenario_fingerprint

ROOT = Path(__file__).resolve().parent.parent
THIS = sys.modules[__name__]   # shipped to the workers by value (they cannot import test/)


def _plan_in_process(job: PlanJob):
    """plan_job's result and the id of the process that ran it."""
    return os.getpid(), plan_job(job)


def _without_runtime(run: dict) -> dict:
    return {k: v for k, v in run.items() if k != 'runtime_s'}  # wall time, not a result


def _square_and_pid(x):
    return x * x, os.getpid()


# Tests run in file order; the two below start their own workers before the module's
# cluster fixture exists, so that no more than two worker processes run at a time.

@pytest.mark.cluster
def test_by_value_ships_a_function_a_worker_cannot_import(tmp_path):
    """A worker started elsewhere (``dask worker``, without test/ on its path) cannot import
    this module: with by_value a job of it runs there; without, it fails (dask's worker
    cannot unpickle the task and quits, so that batch goes last)."""
    with batch.local_cluster(0) as c:
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        worker = subprocess.Popen(
            [sys.executable, '-m', 'distributed.cli.dask_worker', c.scheduler_address,
             '--nworkers', '1', '--nthreads', '1', '--no-dashboard'],
            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            from distributed import Client
            with Client(c, set_as_default=False) as client:
                client.wait_for_workers(1, timeout=120)
            out = io.StringIO()
            shipped = batch.run_jobs(_square_and_pid, [3, 4], scheduler=c.scheduler_address,
                                     retries=0, progress=out, by_value=[THIS])
            assert shipped.ok, shipped.failures   # else the worker is gone: no second batch
            plain = batch.run_jobs(_square_and_pid, [3], scheduler=c.scheduler_address,
                                   retries=0, progress=None)
        finally:
            worker.terminate()
            worker.wait(timeout=60)
    assert [r[0] for r in shipped.results] == [9, 16]
    assert os.getpid() not in {r[1] for r in shipped.results}
    assert '(1 workers, 1 threads)' in out.getvalue()
    assert plain.results == [None]
    assert plain.failures[0].error.startswith('KilledWorker'), plain.failures


@pytest.mark.cluster
def test_two_local_clusters_do_not_race_for_a_port():
    """No dashboard, and the scheduler's HTTP routes on a random loopback port: two clusters
    at once give no 'Port 8787 is already in use' warning, and nothing listens beyond
    127.0.0.1."""
    import psutil
    import warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        with batch.local_cluster(0) as a, batch.local_cluster(0) as b:
            assert a.scheduler_address != b.scheduler_address
            listening = [conn.laddr for conn in psutil.Process().net_connections('tcp')
                         if conn.status == psutil.CONN_LISTEN]
    assert not [str(w.message) for w in caught if 'already in use' in str(w.message)]
    assert listening and all(addr.ip == '127.0.0.1' for addr in listening), listening


def _fingerprinted(path: Path) -> tuple[str, str]:
    return str(path), scenario_fingerprint(load_scenario(path))


@pytest.mark.cluster
def test_plan_jobs_on_a_local_cluster_equal_serial():
    file, fp = _fingerprinted(ROOT / 'config' / 'workspace1.yaml')
    jobs = [PlanJob(file, fp, False, alg, seed, 15, 'numba')
            for alg in ('aco', 'acols_oc') for seed in (0, 3)]
    serial = [plan_job(job) for job in jobs]
    out = io.StringIO()
    res = batch.run_jobs(_plan_in_process, jobs, workers=2, progress=out,
                         label=PlanJob.label, by_value=[THIS])
    assert res.ok and res.failures == []
    assert res.where.startswith('LocalCluster(2 worker processes')
    pids = [pid for pid, _ in res.results]
    assert os.getpid() not in pids and len(set(pids)) == 2   # both workers ran jobs
    assert any(run['feasible'] for run, _ in serial)  # the comparison sees real paths
    for job, (run, curve), (_, (d_run, d_curve)) in zip(jobs, serial, res.results):
        assert (d_run['algorithm'], d_run['seed']) == (job.algorithm, job.seed)  # job order
        assert _without_runtime(d_run) == _without_runtime(run)
        assert np.array_equal(d_curve, curve, equal_nan=True)
    lines = out.getvalue().splitlines()
    assert sum(line.startswith('[') for line in lines) == len(jobs)   # one per finished job
    assert lines[-1].startswith('batch: 4/4 jobs succeeded')
    assert all('elapsed' in line for line in lines if line.startswith('['))


def test_a_plan_job_refuses_a_scenario_file_that_changed(tmp_path):
    """A worker that reads other bytes than the client did (an edited file, another copy)
    fails the job instead of planning on another problem."""
    path = tmp_path / 'ws.yaml'
    path.write_text((ROOT / 'config' / 'workspace1.yaml').read_text())
    (tmp_path / 'cybership2.yaml').write_text((ROOT / 'config' / 'cybership2.yaml').read_text())
    file, fp = _fingerprinted(path)       # what the client read
    text = path.read_text()
    path.write_text(text.replace('[3000.0, 4200.0, 400.0]', '[3000.0, 4200.0, 410.0]'))
    assert path.read_text() != text
    with pytest.raises(ScenarioError, match='other bytes'):
        plan_job(PlanJob(file, fp, False, 'aco', 0, 2, 'numba'))
    file, fp2 = _fingerprinted(path)
    assert fp2 != fp
    assert plan_job(PlanJob(file, fp2, False, 'aco', 0, 2, 'numba'))[0]['iterations'] == 2


@pytest.fixture(scope='module')
def cluster():
    """One LocalCluster of two workers for the failure tests, reached by its address (the
    --scheduler ADDRESS path)."""
    with batch.local_cluster(2) as c:
        yield c.scheduler_address


def _flaky(job):
    """Job (i, dir): i == 1 raises on its first attempt, i == 2 kills its worker process on
    its first attempt, i == 3 always raises; every attempt leaves a line in dir/attempts_i."""
    i, d = job
    marks = Path(d) / f'attempts_{i}'
    first = not marks.exists()
    with marks.open('a') as f:
        f.write(f'{os.getpid()}\n')
    if i == 1 and first:
        raise RuntimeError('first try of job 1')
    if i == 2 and first:
        os._exit(7)   # no exception: the worker process is gone
    if i == 3:
        raise ValueError(f'job 3 always fails (pid {os.getpid()})')
    return i * i


def _attempts(d: Path, i: int) -> int:
    return len((d / f'attempts_{i}').read_text().splitlines())


@pytest.mark.cluster
def test_a_raise_and_a_dead_worker_are_reported_and_retried(cluster, tmp_path):
    jobs = [(i, str(tmp_path)) for i in (0, 1, 2, 4, 5)]   # no always-failing job 3
    out = io.StringIO()
    res = batch.run_jobs(_flaky, jobs, scheduler=cluster, retries=1, progress=out,
                         label=lambda job: f'job{job[0]}', by_value=[THIS])
    text = out.getvalue()
    assert res.failures == [], text
    assert res.results == [0, 1, 4, 16, 25]
    assert _attempts(tmp_path, 1) == 2 and _attempts(tmp_path, 2) == 2
    assert 'job 1 (job1) failed on attempt 1 of 2: RuntimeError: first try of job 1; ' \
           'retrying' in text
    assert 'job 2 (job2) failed on attempt 1 of 2: KilledWorker' in text
    assert 'died while running it' in text
    # the retry of the killed job ran in another process than the one it killed
    pids = (tmp_path / 'attempts_2').read_text().split()
    assert pids[0] != pids[1]


@pytest.mark.parametrize('where', [pytest.param('cluster', marks=pytest.mark.cluster),
                                   'serial'])
def test_a_job_that_always_fails_is_a_failure_and_the_others_are_kept(where, request,
                                                                      tmp_path):
    jobs = [(i, str(tmp_path)) for i in (0, 3, 4)]
    out = io.StringIO()
    scheduler = request.getfixturevalue('cluster') if where == 'cluster' else 'serial'
    res = batch.run_jobs(_flaky, jobs, scheduler=scheduler,
                         retries=2, progress=out, label=lambda job: f'job{job[0]}',
                         by_value=[THIS])
    text = out.getvalue()
    assert res.results == [0, None, 16]
    assert [f.index for f in res.failures] == [1]
    f = res.failures[0]
    assert f.job == jobs[1] and f.attempts == 3 and _attempts(tmp_path, 3) == 3
    assert f.error.startswith('ValueError: job 3 always fails')
    assert 'ValueError' in f.traceback
    assert res.succeeded() == [(0, 0), (2, 16)]
    assert text.count('job 1 (job3) failed on attempt') == 2
    assert 'job 1 (job3) FAILED after 3 attempts: ValueError: job 3 always fails' in text
    assert 'batch: 2/3 jobs succeeded, 1 FAILED' in text


def test_retries_zero_fails_at_once_serially(tmp_path):
    res = batch.run_jobs(_flaky, [(1, str(tmp_path))], scheduler='serial', retries=0,
                         progress=None)
    assert res.results == [None] and res.failures[0].attempts == 1
    assert res.failures[0].error == 'RuntimeError: first try of job 1'


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match='workers 0'):
        batch.run_jobs(abs, [1], workers=0)
    with pytest.raises(ValueError, match='retries -1'):
        batch.run_jobs(abs, [1], retries=-1)


@pytest.mark.cluster
def test_closed_loop_bench_lists_failed_runs_and_exits_1(tmp_path):
    """Every run raises in its worker (an unknown algorithm): reported, retried, listed."""
    out = subprocess.run(
        [sys.executable, str(ROOT / 'bench' / 'bench_closed_loop.py'), '--scenario',
         'config/encounters/headon_v5.yaml', '--seeds', '0-1', '--algorithm', 'nope',
         '--workers', '2', '--retries', '1', '--json', str(tmp_path / 'runs.jsonl')],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 1, out.stderr
    assert 'on a LocalCluster(2 worker processes' in out.stderr
    for seed in (0, 1):
        assert f'headon_v5 seed {seed}) failed on attempt 1 of 2: ReplannerError' in out.stderr
        assert f'- headon_v5 seed {seed}: ReplannerError: ' in out.stdout
    assert '**2 run(s) FAILED** after 2 attempt(s)' in out.stdout
    assert (tmp_path / 'runs.jsonl').read_text() == ''
    assert 'Traceback' not in out.stderr


SCRIPT = textwrap.dedent('''
    import ast, json, sys
    from pathlib import Path
    import usv_interfaces_py.scenario, usv_planner.optimizers, usv_planner.replanner
    import usv_planner.flight, usv_sim.simulation
    import usv_tools.batch, usv_tools.bench
    res = usv_tools.batch.run_jobs(abs, [-1, -2], scheduler='serial', progress=None)
    loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed'))
    print(json.dumps({'results': res.results, 'loaded': loaded}))
''')


def test_core_does_not_import_dask():
    """SPEC §3: dask lives in usv_tools only, and a serial batch does not load it."""
    proc = subprocess.run([sys.executable, '-c', SCRIPT], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out['results'] == [1, 2] and out['loaded'] == []
    import ast
    bad = []
    for pkg in ('usv_interfaces_py', 'usv_sim', 'usv_planner'):
        for path in (ROOT / pkg).rglob('*.py'):
            for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'))):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                         [node.module or ''] if isinstance(node, ast.ImportFrom) else [])
                bad += [f'{path.relative_to(ROOT)}: {n}' for n in names
                        if n.split('.')[0] in ('dask', 'distributed')]
    assert bad == []
