"""Sweeps from Python: here, as ``esaa sweep`` runs them, or in shares on a Dask cluster.

On a cluster, each task is a share of the runs (at most 8, all in flight at once), which its
worker makes as ``esaa sweep`` makes runs: on one lane, against a controller child it starts
(or a controller service given by ``connect=``, e.g. through a zenoh router), or in process.
The runs' folders are written where the worker runs, into a temporary folder, and brought back
whole with the task's result; the sweep's own process writes them into ``out``. So the cluster
needs no shared file system, only this process writes ``out`` (under the folder's lock, each
run renamed into place whole), and a worker that dies loses only its runs in flight: the
scheduler runs the share again, and a run already in place is never written twice.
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
          controllers=None, runs_per_task=None, progress=True, **link):
    """Runs a sweep (a sweep file, or the dict it holds) into `out` and writes its tables, front
    and plots; resumes by run identity as ``esaa sweep`` does.

    Without ``client``, here, as ``esaa sweep`` (``in_flight`` runs at once, ``controllers``
    local controller processes). With ``client`` (a ``distributed.Client``), the runs go to
    the cluster's workers in shares of at most ``runs_per_task`` (default: one share per worker,
    at most 8 runs), each a task (see the module's notes). ``shard=(k, n)`` runs only that share of the runs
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
        skipped, ran, failed = _on_cluster(plan, out, client, link, progress, runs_per_task)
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


def run_share(scenario_tomls, link, retries):
    """A Dask task: a share of a sweep's runs, made together on this worker as ``esaa sweep``
    makes them (in flight on one lane, against one controller child of the worker's, or the
    network's controllers). Returns each run's (identity, files, error)."""
    return _native.run_share(scenario_tomls, coupling(**link), retries=retries, controllers=1)


def _shares(todo, client, runs_per_task):
    """`todo` cut into shares: as many as the workers (so each has one to start with), of at
    most `runs_per_task` runs (8 by default, one lane's group), dealt round-robin so that
    shares are alike."""
    if runs_per_task is not None and (isinstance(runs_per_task, bool)
                                      or not isinstance(runs_per_task, int)
                                      or not 1 <= runs_per_task <= 64):
        raise BadInput(f"runs_per_task: {runs_per_task!r}, must be a whole number 1..=64")
    if runs_per_task is None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        runs_per_task = min(8, -(-len(todo) // workers))
    count = -(-len(todo) // max(1, runs_per_task))
    return [todo[k::count] for k in range(count)]


def _on_cluster(plan, out, client, link, progress, runs_per_task):
    from distributed import as_completed

    lock, todo = plan.prepare(os.fspath(out))
    jobs = plan.jobs
    failed, ran = [], 0
    bar = _progress_bar(len(todo), "sweep", progress)
    bar.unit = "run"
    try:
        # A task is a share of the runs, made together on its worker as `esaa sweep` makes
        # them: a task per run would step each run alone, paying a round of wake-ups per step
        # that a lane shares among its runs. A share's runs are all in flight at once, so a
        # worker that dies loses only runs in flight; the scheduler runs the share again.
        # pure=False: a task is one attempt, never shared with another sweep's.
        futures = {}
        for n, share in enumerate(_shares(todo, client, runs_per_task)):
            key = f"esaa-share-{n}-{os.getpid()}-{id(plan)}"
            tomls = [jobs[i][1] for i in share]
            futures[client.submit(run_share, tomls, link, plan.retries, pure=False,
                                  retries=plan.retries, key=key)] = share
        for future in as_completed(futures):
            share = futures[future]
            try:
                made = future.result()
            except Exception as e:  # the share's task failed every attempt
                failed.extend((jobs[i][0], str(e)) for i in share)
                bar.update(len(share))
                continue
            for i, (identity, files, error) in zip(share, made):
                if error is not None:
                    failed.append((jobs[i][0], error))
                    continue
                try:
                    if plan.commit(os.fspath(out), i, identity, files):
                        ran += 1
                except RunFailed as e:
                    failed.append((jobs[i][0], str(e)))
            bar.update(len(share))
    except KeyboardInterrupt:
        for future in futures:
            future.cancel()
        raise
    finally:
        bar.close()
        lock.release()
    return len(jobs) - len(todo), ran, failed
