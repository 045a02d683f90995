"""Sweeps from Python: here, as ``esaa sweep`` runs them, or each run a task of a Dask cluster.

On a cluster, each worker is a master of its own: it runs its tasks co-simulated against a
controller child it starts once (or a controller service given by ``connect=``, e.g. through a
zenoh router), or in process. A run's folder is written where the worker runs, into a temporary
folder, and brought back whole with the task's result; the sweep's own process writes it into
``out``. So the cluster needs no shared file system, only this process writes ``out`` (under the
folder's lock, each run renamed into place whole), and a worker that dies loses only its runs in
flight: the scheduler runs them again, and a run already in place is never written twice.
"""

import os
from dataclasses import dataclass, field
from pathlib import Path

from . import _native
from ._api import _progress_bar, coupling, watched
from ._native import BadInput, RunFailed


@dataclass
class Swept:
    """What a sweep did: runs finished before, run now, failed (id, error); with ``out`` its
    folder (runs/, sweep.csv, summary.json, front.md, plots/, a paper sweep's claims.json) and
    a paper sweep's claims table."""

    out: Path
    skipped: int
    ran: int
    failed: list = field(default_factory=list)
    claims: str = None


def _plan(source, shard, in_flight, retries, controllers):
    if isinstance(source, _native.Sweep):
        plan = source
    elif isinstance(source, dict):
        plan = _native.Sweep.from_dict(source, os.getcwd())
    elif isinstance(source, (str, os.PathLike)):
        plan = _native.Sweep.load(os.fspath(source))
    else:
        raise BadInput(f"sweep: a {type(source).__name__} is not a sweep (a file or a dict)")
    plan = plan.with_settings(in_flight=in_flight, retries=retries, controllers=controllers)
    if shard is not None:
        try:
            k, n = shard
        except (TypeError, ValueError):
            raise BadInput(f"shard: {shard!r}, (k, n) expected") from None
        plan = plan.shard(k, n)
    return plan


def paper_sweep(seeds):
    """The paper's five cases over seeds 1..seeds, for :func:`sweep` (``esaa paper --seeds``)."""
    return _native.Sweep.paper(seeds)


def sweep(source, out, *, client=None, shard=None, in_flight=None, retries=None,
          controllers=None, progress=True, **link):
    """Runs a sweep (a sweep file, or the dict it holds) into `out` and writes its tables, front
    and plots; resumes by run identity as ``esaa sweep`` does.

    Without ``client``, here, as ``esaa sweep`` (``in_flight`` runs at once, ``controllers``
    local controller processes). With ``client`` (a ``distributed.Client``), each run is a task
    on the cluster (see the module's notes). ``shard=(k, n)`` runs only that share of the runs
    (``--shard K/N``). ``link`` is how plant and controller couple (:func:`esaa.run`'s keywords:
    ``in_process``, ``connect``, ``tls``, ...). Runs that failed every attempt raise
    :class:`RunFailed` after the tables are written; the exception's ``.swept`` says what ran.
    """
    plan = _plan(source, shard, in_flight, retries, controllers)
    out = Path(out)
    c = coupling(**link)
    if client is None:
        skipped, ran, failed = watched(lambda: plan.execute(os.fspath(out), c), plan.steps,
                                       "sweep", progress)
    else:
        skipped, ran, failed = _on_cluster(plan, out, client, link, progress)
    claims = plan.report(os.fspath(out))
    swept = Swept(out, skipped, ran, failed, claims)
    if failed:
        e = RunFailed(f"runs {', '.join(i for i, _ in failed)} failed: {failed[0][1]}; "
                      "run the same sweep again to retry them")
        e.swept = swept
        raise e
    return swept


def merge(source, out, shares):
    """Brings the finished runs of the shares' folders into `out` by run identity and writes the
    tables (``esaa sweep --merge``); raises :class:`RunFailed` naming runs none of them holds."""
    plan = _plan(source, None, None, None, None)
    kept, taken, missing = plan.merge(os.fspath(out), [os.fspath(s) for s in shares])
    claims = plan.report(os.fspath(out))
    swept = Swept(Path(out), kept, taken, [(i, "finished in none of the shares") for i in missing],
                  claims)
    if missing:
        e = RunFailed(f"runs {', '.join(missing)} are finished in none of the folders merged")
        e.swept = swept
        raise e
    return swept


def run_task(scenario_toml, link):
    """A Dask task: one run of a sweep on this worker. Returns (identity, [(name, bytes)])."""
    return _native.run_job(scenario_toml, coupling(**link))


def _on_cluster(plan, out, client, link, progress):
    from distributed import as_completed

    lock, todo = plan.prepare(os.fspath(out))
    jobs = plan.jobs
    failed, ran = [], 0
    bar = _progress_bar(len(todo), "sweep", progress)
    bar.unit = "run"
    try:
        # pure=False: a task is one attempt at a run, never shared with another sweep's;
        # retries: a run that raises is tried again, as the CLI's sweep retries it.
        futures = {client.submit(run_task, jobs[i][1], link, pure=False, retries=plan.retries,
                                 key=f"esaa-run-{jobs[i][0]}-{os.getpid()}-{id(plan)}"): i
                   for i in todo}
        for future in as_completed(futures):
            i = futures[future]
            try:
                identity, files = future.result()
            except Exception as e:  # the run failed every attempt
                failed.append((jobs[i][0], str(e)))
            else:
                try:
                    if plan.commit(os.fspath(out), i, identity, files):
                        ran += 1
                except RunFailed as e:
                    failed.append((jobs[i][0], str(e)))
            bar.update(1)
    except KeyboardInterrupt:
        for future in futures:
            future.cancel()
        raise
    finally:
        bar.close()
        lock.release()
    return len(jobs) - len(todo), ran, failed
