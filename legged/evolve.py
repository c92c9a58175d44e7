"""Run a staged evolution: every stage of a protocol, checkpointed every generation.

One evolution (``evolve``) walks the robot's stages in order. Stage k evolves
only the genes of its mask (``legged.stages.stage_masks``). Stage 0 starts
from random genes (``legged.ga.init``); stage k > 0 inherits: its base genome
is the champion of stage k-1 mapped by the stage's ``inherit`` hook (default:
unchanged, new genes 0; ``legged.stages.inherit_base``), genome 0 of its first
population is that base exactly and the others carry its new genes moved by
N(0, seed_sigma^2) (``GAParams.seed_sigma``). Per generation:

    genomes = ask(state)
    fitness = mean over the stage's episodes of robot.evaluate(genome, active, task, seed_e)
    state   = tell(state, fitness)
    write checkpoint.npz and log.csv (atomic replace)

Seeds: GA seed of stage k = ``derive_seeds(seed, n_stages)[k]``; the episode
seeds of generation g are shared by all genomes of that generation and are a
pure function of (stage seed, g, episode), so a fitness value does not depend
on the executor, the number of workers or an interruption.

The champion of a stage is the best genome told during that stage (highest
fitness ever recorded, first one on ties).

Files in ``out_dir``: ``checkpoint.npz`` (plain arrays + one JSON string, no
pickles, with a SHA-256 over its content), ``log.csv``
(``stage,generation,evaluations,best,mean,sd``, floats written with ``repr``),
``champion.json`` (the latest stage champion). A resumed run re-creates these
files byte for byte as an uninterrupted run would.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from legged import ga as ga_mod
from legged import robots
from legged.ga import GAParams, GAState
from legged.stages import (
    Stage,
    active_modules,
    check_stages,
    inherit_base,
    inherit_name,
    own_masks,
    stage_masks,
)
from swarm import parallel
from swarm.kernels import rng

CHECKPOINT = "checkpoint.npz"
LOG = "log.csv"
CHAMPION = "champion.json"
FORMAT = "legged-checkpoint-2"       # 2: stages record freeze and inherit
LOG_HEADER = "stage,generation,evaluations,best,mean,sd\n"
DEFAULT_GA = GAParams()


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be read, fails its checksum, or belongs to another run."""


class EvolveResult(NamedTuple):
    """Outcome of one evolution (also on disk in ``out_dir``)."""

    champion: np.ndarray          # (n_params,) final stage's champion
    fitness: float                # its recorded fitness
    stage_champions: list         # per finished stage: (genome, fitness)
    log: np.ndarray               # (rows, 6): stage, generation, evaluations, best, mean, sd
    finished: bool                # False if stopped by ``max_generations``
    out_dir: Path


def episode_seed(stage_seed: int, generation: int, episode: int) -> int:
    """Seed of episode ``episode`` of every evaluation in ``generation`` (>= 0, < 2**63)."""
    return int(rng.hash64(stage_seed, rng.STREAM_SEED_DERIVE, episode, generation, 1)
               >> np.uint64(1))


def evaluate_chunk(task: tuple) -> list[float]:
    """Worker task: mean fitness over episodes for a block of genomes.

    task = (robot name, genomes (m, n), active (n_modules,), stage task, seeds).
    Module-level so process and Dask executors can import it.
    """
    robot_name, genomes, active, stage_task, seeds = task
    robot = robots.get(robot_name)
    out = []
    for g in genomes:
        s = 0.0
        for sd in seeds:
            s += float(robot.evaluate(g, active, stage_task, int(sd)))
        out.append(s / len(seeds))
    return out


def evaluate_population(robot_name: str, genomes: np.ndarray, active: np.ndarray,
                        stage_task: Any, seeds: Sequence[int], executor: str = "serial",
                        workers: int = 1, scheduler: str | None = None) -> np.ndarray:
    """Fitness (pop,) of ``genomes``, split in ``workers`` blocks over ``map_tasks``."""
    n_blocks = max(1, min(int(workers), len(genomes)))
    bounds = np.linspace(0, len(genomes), n_blocks + 1).astype(int)
    tasks = [(robot_name, genomes[bounds[b]:bounds[b + 1]], active, stage_task,
              tuple(int(s) for s in seeds)) for b in range(n_blocks)]
    fitness = np.empty(len(genomes))
    for oc in parallel.map_tasks(evaluate_chunk, tasks, executor=executor,
                                 workers=workers, scheduler=scheduler):
        if not oc.ok:
            raise RuntimeError(f"fitness evaluation failed:\n{oc.error}")
        fitness[bounds[oc.index]:bounds[oc.index + 1]] = oc.value
    return fitness


# ---- atomic files -----------------------------------------------------------

def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _digest(meta: dict, arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256(json.dumps(meta, sort_keys=True).encode())
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_checkpoint(path: Path, meta: dict, arrays: dict[str, np.ndarray]) -> None:
    """Write ``meta`` (JSON-able) and ``arrays`` to one .npz, atomically, with a checksum."""
    meta = dict(meta, sha256=_digest(meta, arrays))
    buf = io.BytesIO()
    np.savez(buf, meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8),
             **arrays)
    _atomic_write_bytes(path, buf.getvalue())


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """Read and verify a checkpoint; ``CheckpointError`` if unreadable or altered."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(arrays.pop("meta").tobytes().decode())
    except Exception as exc:  # noqa: BLE001 - any failure to parse means corrupt
        raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a {FORMAT} file")
    stored = meta.pop("sha256", None)
    if stored != _digest(meta, arrays):
        raise CheckpointError(f"{path}: checksum mismatch (file corrupt or edited)")
    return meta, arrays


def _log_text(log: np.ndarray) -> str:
    rows = [f"{int(r[0])},{int(r[1])},{int(r[2])},{float(r[3])!r},{float(r[4])!r},"
            f"{float(r[5])!r}\n" for r in log]
    return LOG_HEADER + "".join(rows)


def _champion_json(robot: str, protocol: str, seed: int, stages: Sequence[Stage], k: int,
                   active: np.ndarray, genome: np.ndarray, fitness: float,
                   module_names: Sequence[str]) -> str:
    return json.dumps({
        "robot": robot, "protocol": protocol, "seed": int(seed),
        "stage": stages[k].name, "stage_index": int(k), "n_stages": len(stages),
        "active_modules": [m for m, a in zip(module_names, active, strict=True) if a],
        "task": task_to_json(stages[k].task),
        "fitness": float(fitness), "genome": [float(g) for g in genome],
    }, indent=1) + "\n"


def task_to_json(task: Any) -> Any:
    """A stage task as JSON data: NamedTuples become dicts (recursively), tuples lists."""
    if hasattr(task, "_asdict"):
        return {k: task_to_json(v) for k, v in task._asdict().items()}
    if isinstance(task, (list, tuple)):
        return [task_to_json(v) for v in task]
    if isinstance(task, (np.integer, np.floating)):
        return task.item()
    if task is None or isinstance(task, (bool, int, float, str)):
        return task
    return repr(task)


def task_from_json(default: Any, data: Any) -> Any:
    """Overlay stored ``data`` on a robot's ``default`` task of the same shape."""
    if hasattr(default, "_asdict") and isinstance(data, dict):
        return default._replace(**{k: task_from_json(getattr(default, k), v)
                                   for k, v in data.items() if k in default._fields})
    if isinstance(default, tuple) and isinstance(data, list):
        return tuple(data)
    if isinstance(default, (bool, int, float, str)) and isinstance(data, (bool, int, float,
                                                                          str)):
        return type(default)(data)
    return default


# ---- the run ----------------------------------------------------------------

def _ga_params_json(p: GAParams) -> dict:
    return {k: (float(v) if isinstance(v, float) else int(v)) for k, v in p._asdict().items()}


def _state_arrays(state: GAState, champions: list, log: list) -> dict[str, np.ndarray]:
    n = state.base.size
    return {
        "population": state.population, "base": state.base, "mask": state.mask,
        "best_genome": state.best_genome,
        "best_fitness": np.array([state.best_fitness]),
        "last_fitness": state.last_fitness,
        "champions": (np.array([c[0] for c in champions]) if champions
                      else np.zeros((0, n))),
        "champion_fitness": np.array([c[1] for c in champions], dtype=np.float64),
        "log": np.array(log, dtype=np.float64).reshape(-1, 6),
    }


def evolve(robot: str, protocol: str, seed: int, out_dir: str | Path,
           ga: GAParams = DEFAULT_GA, executor: str = "serial", workers: int = 1,
           scheduler: str | None = None, resume: bool = False,
           max_generations: int | None = None, progress: bool = False,
           stages: Sequence[Stage] | None = None) -> EvolveResult:
    """Evolve every stage of ``protocol`` for ``robot``; files go to ``out_dir``.

    resume: continue from ``out_dir/checkpoint.npz`` (start fresh if there is
    none); without it an existing checkpoint is an error, never overwritten.
    max_generations: stop after this many generations in this call (an
    "interruption"; ``resume=True`` continues). stages: override the robot's
    stage list (tests, studies with a reduced budget).
    """
    ga_mod.check_params(ga)
    parallel.check_executor(executor, workers)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    bot = robots.get(robot)
    net = bot.build_network()
    stages = tuple(bot.stages(protocol) if stages is None else stages)
    check_stages(net, stages)
    masks = stage_masks(net, stages)
    own = own_masks(net, stages)
    stage_seeds = rng.derive_seeds(seed, len(stages))
    out = Path(out_dir)
    ckpt = out / CHECKPOINT
    meta_run = {"format": FORMAT, "robot": robot, "protocol": protocol, "seed": int(seed),
                "ga": _ga_params_json(ga), "stages": [s.name for s in stages],
                "generations": [int(s.generations) for s in stages],
                "episodes": [int(s.episodes) for s in stages],
                "freeze": [bool(s.freeze) for s in stages],
                "inherit": [inherit_name(s) for s in stages], "n_params": net.n_params}

    champions: list = []
    log: list = []
    k, state = 0, None
    if ckpt.exists():
        if not resume:
            raise FileExistsError(f"{ckpt} exists; pass resume=True (--resume) to continue "
                                  "it, or choose another output directory")
        meta, arr = read_checkpoint(ckpt)
        for key, want in meta_run.items():
            if meta.get(key) != want:
                raise CheckpointError(f"{ckpt}: belongs to another run ({key} = "
                                      f"{meta.get(key)!r}, this run has {want!r})")
        k = int(meta["stage_index"])
        champions = [(arr["champions"][i].copy(), float(arr["champion_fitness"][i]))
                     for i in range(arr["champions"].shape[0])]
        log = [list(r) for r in arr["log"]]
        # generation 0 means stage k has not started: its GA state is built from the
        # champion below, not from the arrays, which hold the finished stage's state
        if k < len(stages) and int(meta["generation"]) > 0:
            state = GAState(arr["population"].copy(), int(meta["generation"]),
                            int(stage_seeds[k]), arr["base"].copy(),
                            arr["mask"].astype(np.bool_), arr["best_genome"].copy(),
                            float(arr["best_fitness"][0]), arr["last_fitness"].copy(), ga)
    out.mkdir(parents=True, exist_ok=True)

    total = sum(int(s.generations) for s in stages)
    done = len(log)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=total, initial=done, desc=f"{robot}/{protocol} seed {seed}",
                   unit="gen", leave=False)
    ran = 0
    try:
        while k < len(stages):
            st = stages[k]
            active = active_modules(net, stages, k)
            if state is None:
                if champions:
                    base = inherit_base(net, st, champions[-1][0], own[k])
                    state = ga_mod.init(ga, int(stage_seeds[k]), base, masks[k],
                                        seed_mask=own[k])
                else:
                    state = ga_mod.init(ga, int(stage_seeds[k]), np.zeros(net.n_params),
                                        masks[k])
            while state.generation < int(st.generations):
                if max_generations is not None and ran >= max_generations:
                    return _result(champions, log, False, out, state)
                genomes, state = ga_mod.ask(state)
                seeds = [episode_seed(int(stage_seeds[k]), state.generation, e)
                         for e in range(int(st.episodes))]
                fit = evaluate_population(robot, genomes, active, st.task, seeds,
                                          executor, workers, scheduler)
                g = state.generation
                state = ga_mod.tell(state, fit)
                evaluations = (log[-1][2] if log else 0) + len(fit) * int(st.episodes)
                log.append([k, g, evaluations, float(fit.max()), float(fit.mean()),
                            float(fit.std())])
                ran += 1
                if state.generation == int(st.generations):       # stage finished
                    champions.append((state.best_genome.copy(), float(state.best_fitness)))
                    _atomic_write_bytes(out / CHAMPION, _champion_json(
                        robot, protocol, seed, stages, k, active, state.best_genome,
                        state.best_fitness, net.module_names).encode())
                    k_next = k + 1
                else:
                    k_next = k
                meta = dict(meta_run, stage_index=k_next, generation=(
                    state.generation if k_next == k else 0))
                write_checkpoint(ckpt, meta, _state_arrays(state, champions, log))
                _atomic_write_bytes(out / LOG, _log_text(np.array(log)).encode())
                if bar is not None:
                    bar.update(1)
            k, state = k + 1, None
    finally:
        if bar is not None:
            bar.close()
    return _result(champions, log, True, out, None)


def _result(champions: list, log: list, finished: bool, out: Path,
            state: GAState | None) -> EvolveResult:
    if champions:
        genome, fit = champions[-1]
    elif state is not None:
        genome, fit = state.best_genome, state.best_fitness
    else:  # pragma: no cover - no generation ran
        genome, fit = np.zeros(0), -np.inf
    return EvolveResult(np.array(genome), float(fit), champions,
                        np.array(log, dtype=np.float64).reshape(-1, 6), finished, out)


# ---- many runs ---------------------------------------------------------------

def _run_task(task: tuple) -> dict:
    """Worker task for ``evolve_batch``: one evolution, serial evaluations."""
    robot, protocol, seed, out_dir, ga_json, resume, stages = task
    res = evolve(robot, protocol, seed, out_dir, GAParams(**ga_json), resume=resume,
                 stages=stages)
    return {"seed": seed, "out_dir": str(out_dir), "fitness": res.fitness,
            "champion": [float(g) for g in res.champion],
            "stage_fitness": [float(f) for _, f in res.stage_champions],
            "stage_champions": [[float(x) for x in g] for g, _ in res.stage_champions]}


def run_dir(out_dir: Path, i: int) -> Path:
    """Folder of run ``i`` inside a multi-run output folder."""
    return Path(out_dir) / f"run_{i:03d}"


class RunSpec(NamedTuple):
    """One evolution of a batch (``evolve_batch``)."""

    robot: str
    protocol: str
    seed: int
    out_dir: str
    stages: tuple | None = None        # None: the robot's stages(protocol)


def evolve_batch(specs: Sequence[RunSpec], ga: GAParams = DEFAULT_GA,
                 executor: str = "process", workers: int = 1, scheduler: str | None = None,
                 resume: bool = False, progress: bool = False,
                 desc: str = "runs") -> list[dict]:
    """Independent evolutions (any robots and protocols), one per worker task.

    Returns per spec (in order): seed, out_dir, final champion and its fitness,
    per-stage champion fitness. A finished run resumed returns its stored result.
    """
    tasks = [(r.robot, r.protocol, int(r.seed), str(r.out_dir), _ga_params_json(ga), resume,
              None if r.stages is None else tuple(r.stages)) for r in specs]
    results: list = [None] * len(tasks)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc=desc, unit="run")
    try:
        for oc in parallel.map_tasks(_run_task, tasks, executor=executor, workers=workers,
                                     scheduler=scheduler):
            if not oc.ok:
                r = specs[oc.index]
                raise RuntimeError(f"run {oc.index} ({r.protocol}, seed {r.seed}) failed:\n"
                                   f"{oc.error}")
            results[oc.index] = oc.value
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return results


def evolve_runs(robot: str, protocol: str, seeds: Sequence[int], out_dir: str | Path,
                ga: GAParams = DEFAULT_GA, executor: str = "process", workers: int = 1,
                scheduler: str | None = None, resume: bool = False,
                stages: Sequence[Stage] | None = None, progress: bool = False) -> list[dict]:
    """Independent evolutions of one protocol, one per seed, in parallel.

    Run i writes to ``out_dir/run_{i:03d}``. Returns per run (in seed order):
    seed, out_dir, final champion and its fitness, per-stage champion fitness.
    """
    specs = [RunSpec(robot, protocol, int(s), str(run_dir(Path(out_dir), i)),
                     None if stages is None else tuple(stages)) for i, s in enumerate(seeds)]
    return evolve_batch(specs, ga, executor, workers, scheduler, resume, progress,
                        desc=f"{robot}/{protocol} runs")
