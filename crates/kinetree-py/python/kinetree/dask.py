"""kinetree on a Dask cluster: the batch functions and IK mapped over chunks
of configurations or targets, and any function mapped over clip files.

The same code runs on a ``LocalCluster`` on one machine and against a real
scheduler::

    from dask.distributed import Client, LocalCluster
    import kinetree, kinetree.dask

    client = Client(LocalCluster(n_workers=2, threads_per_worker=1))  # or Client("tcp://scheduler:8786")
    model = kinetree.load("panda.urdf")
    Q = np.stack([model.random(s) for s in range(1_000_000)])
    poses = kinetree.dask.map_batches(client, "frame_placements", model, Q, frame="panda_link8")
    answers = kinetree.dask.ik(client, model, "panda_link8", targets)

Models pickle as the file they came from (an absolute path, or
``builtin:NAME``): every worker must see that path (a shared file system,
or the same files at the same place). Chunks are processed in order and
concatenated, so results equal a single-process call's bit for bit.
Each chunk runs on the worker's cores (``threads=`` goes through).
"""

from __future__ import annotations

from typing import Any, Callable, Iterable, List

import numpy as np

import kinetree

#: Rows per task: large enough that a task's overhead (milliseconds) is small beside its work.
DEFAULT_CHUNK = 20_000


def _chunks(n: int, chunk: int) -> List[slice]:
    if chunk < 1:
        raise kinetree.InputError(f"chunk={chunk}: expected a positive number of rows")
    return [slice(a, min(a + chunk, n)) for a in range(0, n, chunk)]


_MODELS: dict = {}


def _model(source: str, floating_base: bool) -> kinetree.Model:
    """A worker's model, read once per worker process."""
    key = (source, floating_base)
    if key not in _MODELS:
        _MODELS[key] = kinetree.load(source, floating_base=floating_base)
    return _MODELS[key]


def map_batches(client, name: str, model: kinetree.Model, *arrays: np.ndarray,
                chunk: int = DEFAULT_CHUNK, **kwargs: Any) -> np.ndarray:
    """``kinetree.NAME(model, *arrays, **kwargs)`` on the cluster, the stacked
    ``arrays`` (same number of rows) cut into chunks of ``chunk`` rows.

    ``name`` is one of the batch functions (``frame_placements``,
    ``forward_kinematics``, ``frame_jacobian``, ``rnea``, ``aba``, ``crba``,
    ``gravity_torque``, ``nonlinear_effects``, ``center_of_mass``,
    ``kinetic_energy``). Frames are keyword arguments (``frame=...``).
    """
    if not callable(getattr(kinetree, name, None)) or name.startswith("_") or name in ("load", "load_clip", "ik"):
        raise kinetree.InputError(f"{name!r} is not a kinetree batch function")
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]
    if not arrays or any(a.ndim < 2 or a.shape[0] != arrays[0].shape[0] for a in arrays):
        raise kinetree.InputError("map_batches takes stacked (N, ...) arrays with the same N")
    frame = kwargs.pop("frame", None)
    parts = _chunks(arrays[0].shape[0], chunk)
    spec = (model.source, model.floating_base)
    futures = [client.submit(_call, name, spec, [a[s] for a in arrays], frame, kwargs, pure=False)
               for s in parts]
    return np.concatenate(client.gather(futures), axis=0)


def _call(name, spec, arrays, frame, kwargs):
    model = _model(*spec)
    if frame is None:
        return getattr(kinetree, name)(model, *arrays, **kwargs)
    return getattr(kinetree, name)(model, *arrays, frame, **kwargs)


def _solve(spec, frame, targets, seeds, kwargs):
    return kinetree.ik(_model(*spec), frame, targets, seed=seeds, **kwargs)


def ik(client, model: kinetree.Model, frame, targets: np.ndarray, seed: np.ndarray | None = None,
       chunk: int = 5_000, **kwargs: Any) -> kinetree.IkResults:
    """``kinetree.ik`` for (N, 4, 4) or (N, 3) targets on the cluster, in chunks of ``chunk`` targets."""
    targets = np.ascontiguousarray(targets, dtype=np.float64)
    if targets.ndim not in (2, 3):
        raise kinetree.InputError(f"targets have shape {targets.shape}; expected (N, 4, 4) or (N, 3)")
    seeds = None if seed is None else np.asarray(seed, dtype=np.float64)
    spec = (model.source, model.floating_base)
    futures = []
    for s in _chunks(targets.shape[0], chunk):
        part_seeds = seeds[s] if seeds is not None and seeds.ndim == 2 else seeds
        futures.append(client.submit(_solve, spec, frame, targets[s], part_seeds, kwargs, pure=False))
    parts = client.gather(futures)
    return kinetree.IkResults(
        np.concatenate([p.q for p in parts]),
        np.concatenate([p.converged for p in parts]),
        [s for p in parts for s in p.status],
        np.concatenate([p.position_error for p in parts]),
        np.concatenate([p.rotation_error for p in parts]),
        np.concatenate([p.iterations for p in parts]),
        np.concatenate([p.restarts for p in parts]),
    )


def map_clips(client, paths: Iterable[str], function: Callable[[kinetree.Clip], Any]) -> List[Any]:
    """``function(kinetree.load_clip(path))`` for each file, on the cluster; results in the order of ``paths``.

    ``function`` must be picklable (a module-level function) and return
    something picklable (numpy arrays, numbers).
    """
    futures = [client.submit(_clip_task, str(p), function, pure=False) for p in paths]
    return client.gather(futures)


def _clip_task(path, function):
    return function(kinetree.load_clip(path))
