"""esosmc from Python: scenarios, runs, sweeps, Bode analyses, tunes, Monte
Carlo studies, models (URDF robots and scenario plants), and the
ESO-based sliding-mode controllers for your own simulation loop.

Thin over the Rust library: the same scenario files, the same key paths as
``esosmc sweep --set``, the same numbers bit for bit, and the command line's
messages as the exceptions' text (``InputError`` for what the command refuses
with exit code 2, ``RunError`` for a failed run, exit code 1).

>>> import esosmc
>>> s = esosmc.Scenario.load("scenarios/paper/case1.toml")   # doctest: +SKIP
>>> s.set("controller[*].channel[0].k", 40.0)                 # doctest: +SKIP
>>> r = s.run()                                               # doctest: +SKIP
>>> r.metrics[0]["mean_abs_error_deg"]                        # doctest: +SKIP
"""

from __future__ import annotations

import concurrent.futures
import csv
import io
import json
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import Adrc, ControlFault, InputError, Pid, RunError, SlidingMode

__all__ = [
    "Adrc",
    "BodeResult",
    "ModelResult",
    "MonteCarloResult",
    "TuneResult",
    "ControlFault",
    "InputError",
    "Pid",
    "RunError",
    "RunResult",
    "Scenario",
    "SlidingMode",
    "SweepResult",
    "bode",
    "model",
    "montecarlo",
    "sweep",
    "tune",
]
__version__: str = _native.__version__


def _pandas() -> Any:
    """The pandas module, or an ImportError saying how to get it."""
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("to_pandas needs pandas: pip install pandas") from e
    return pandas


class Scenario:
    """A validated scenario (the TOML of ``esosmc run FILE``).

    Build one with :meth:`load`, :meth:`from_toml` or :meth:`from_dict`;
    change keys with :meth:`set`; run it with :meth:`run`. A scenario is
    validated whenever it is built or changed: bad input raises
    :class:`InputError` with the command line's ``FILE:LINE: key`` text.
    """

    __slots__ = ("_native",)

    def __init__(self, native: _native.NativeScenario) -> None:
        """Wraps a native scenario; use :meth:`load`, :meth:`from_toml` or
        :meth:`from_dict`."""
        self._native = native

    @classmethod
    def load(cls, path: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """Reads and validates the scenario file ``path`` (errors name it as
        given, as the command line does)."""
        return cls(_native.NativeScenario.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>") -> "Scenario":
        """Validates scenario TOML ``text``; ``name`` stands for the file in
        errors."""
        return cls(_native.NativeScenario.from_toml(text, name))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], name: str = "<dict>") -> "Scenario":
        """Validates a scenario given as nested dicts and lists (the tables of
        its TOML; errors name keys, without lines)."""
        return cls(_native.NativeScenario.from_json(json.dumps(d, allow_nan=True), name))

    def set(self, key: str, value: Any) -> None:
        """Sets ``key`` to ``value`` in place, with the key paths of
        ``esosmc sweep --set`` (``controller[*].channel[0].k``,
        ``simulation.integrator``; ``[*]`` for every element). The changed
        scenario is validated first: on error nothing changes."""
        self._native = self._native.with_key(key, json.dumps(value, allow_nan=True))

    def copy(self) -> "Scenario":
        """An independent copy (setting a key of one leaves the other as it
        was)."""
        return Scenario(self._native)

    @property
    def name(self) -> str:
        """What errors call the scenario: the path for a file."""
        return self._native.name

    @property
    def scenario_name(self) -> str:
        """The scenario's own ``name`` key."""
        return self._native.scenario_name

    def to_toml(self) -> str:
        """The TOML text (the file's own for a loaded, unchanged scenario)."""
        return self._native.text

    def __repr__(self) -> str:
        return f"Scenario({self.scenario_name!r} from {self.name!r})"

    def __reduce__(self) -> Any:
        return (Scenario.from_toml, (self.to_toml(), self.name))

    def run(self, metrics_only: bool = False, tracking_only: bool = False) -> "RunResult":
        """Runs every controller (``esosmc run``). ``metrics_only`` keeps no
        time series; ``tracking_only`` computes the tracking-error metrics
        only (``--tracking-only``, the fastest). Raises :class:`RunError` when
        a run diverges, with the command line's message."""
        mode = "tracking" if tracking_only else "metrics" if metrics_only else "all"
        text, columns, data = self._native.run(mode)
        return RunResult(text, columns, data)

    def bode(
        self, omega: Optional[Sequence[float]] = None, at: Optional[Sequence[float]] = None
    ) -> "BodeResult":
        """The frequency analysis of every controller (``esosmc bode``); see
        :func:`bode`."""
        return bode(self, omega=omega, at=at)


class RunResult:
    """What :meth:`Scenario.run` returns.

    * :attr:`document`: the metrics document, equal to ``esosmc run --json``
      (:meth:`to_json` gives its bytes);
    * :attr:`metrics`: one dict per controller and channel;
    * :attr:`timeseries`: the CSV's columns (``t``, ``r.<ch>``,
      ``<controller>.<ch>.<field>``) as numpy arrays, views of one array
      (:attr:`timeseries_array`, one row per column) copied once from Rust.
    """

    __slots__ = ("_json", "document", "timeseries", "timeseries_array")

    def __init__(self, text: str, columns: List[str], data: Optional[np.ndarray]) -> None:
        """Wraps the native run's output; built by :meth:`Scenario.run`."""
        self._json = text
        self.document: Dict[str, Any] = json.loads(text)
        self.timeseries_array: Optional[np.ndarray] = data
        self.timeseries: Dict[str, np.ndarray] = (
            {} if data is None else {name: data[i] for i, name in enumerate(columns)}
        )

    def to_json(self) -> str:
        """The metrics document as ``esosmc run --json`` prints it (without
        the final newline)."""
        return self._json

    @property
    def metrics(self) -> List[Dict[str, Any]]:
        """One dict per controller and channel: ``controller``, ``kind``,
        then the channel's metrics as in the document."""
        rows = []
        for entry in self.document["results"]:
            for channel in entry["channels"]:
                row = {"controller": entry["controller"], "kind": entry["kind"]}
                row.update(channel)
                rows.append(row)
        return rows

    def to_pandas(self) -> Any:
        """:attr:`metrics` as a pandas DataFrame (needs pandas)."""
        return _pandas().DataFrame(self.metrics)

    def timeseries_frame(self) -> Any:
        """:attr:`timeseries` as a pandas DataFrame (needs pandas)."""
        return _pandas().DataFrame(self.timeseries)


class SweepResult:
    """What :func:`sweep` returns: the CSV of ``esosmc sweep`` (its bytes,
    :attr:`csv`), its rows as dicts of strings (:attr:`rows`) and as a
    DataFrame (:meth:`to_pandas`)."""

    __slots__ = ("csv",)

    def __init__(self, text: str) -> None:
        """Wraps the CSV text; built by :func:`sweep`."""
        self.csv: str = text

    @property
    def rows(self) -> List[Dict[str, str]]:
        """One dict per point, controller and channel (values as in the CSV)."""
        return list(csv.DictReader(io.StringIO(self.csv)))

    def to_pandas(self) -> Any:
        """The CSV as a DataFrame (numbers parsed; needs pandas)."""
        return _pandas().read_csv(io.StringIO(self.csv))


def _literal(v: Any) -> str:
    """One value as the TOML literal a ``--set`` list holds."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, np.integer, np.floating)):
        return repr(v.item() if isinstance(v, np.generic) else v)
    if isinstance(v, str):
        return json.dumps(v)
    raise InputError(f"sweep values must be numbers, booleans or strings, found {v!r}")


def _specs(axes: Union[Mapping[str, Any], Sequence[str]]) -> List[str]:
    """The axes as ``--set KEY=VALUES`` specs: a mapping's values are a list
    of values or a ``start:stop:count[:log]`` string; a sequence holds the
    specs themselves."""
    if isinstance(axes, Mapping):
        out = []
        for key, values in axes.items():
            if isinstance(values, str):
                out.append(f"{key}={values}")
            else:
                out.append(f"{key}=" + ",".join(_literal(v) for v in values))
        return out
    return list(axes)


def _scenario(scenario: Union[Scenario, str, "os.PathLike[str]"]) -> Scenario:
    """``scenario``, loading it when it is a path."""
    return scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)


def _sweep_shard(text: str, name: str, specs: List[str], full: bool, index: int, count: int) -> str:
    """One shard of a sweep (a module-level function, so any executor can
    pickle it): its CSV, header included."""
    return _native.sweep_shard(text, name, specs, full, index, count)


def _merge_csv(parts: Iterable[str]) -> str:
    """The shards' CSVs as one: the first header, then every shard's rows in
    order."""
    out = []
    for i, part in enumerate(parts):
        out.append(part if i == 0 else part.split("\n", 1)[1])
    return "".join(out)


def sweep(
    scenario: Union[Scenario, str, "os.PathLike[str]"],
    axes: Union[Mapping[str, Any], Sequence[str]],
    full: bool = False,
    executor: Optional[concurrent.futures.Executor] = None,
    shards: Optional[int] = None,
) -> SweepResult:
    """Runs the scenario over a grid of key values (``esosmc sweep``).

    ``axes`` maps each key to its values (a list, or ``"start:stop:count"``
    / ``"start:stop:count:log"``), the first varying slowest; or is a list of
    ``"KEY=VALUES"`` specs. ``full`` adds every metric (``--full``). A
    diverging point is a row with its status, not an error.

    With ``executor`` (any :class:`concurrent.futures.Executor`, such as a
    ``dask.distributed.Client``'s ``get_executor()``), the points are split
    into ``shards`` shards (default: one per point, at most 64): shard ``i``
    of ``K`` runs the contiguous block of points ``floor(i*n/K) ..
    floor((i+1)*n/K)``. The merged CSV is the same bytes as the run in one
    process. The grid is validated here first, so bad input raises
    :class:`InputError` before any work is sent.
    """
    s = _scenario(scenario)
    specs = _specs(axes)
    text, name = s.to_toml(), s.name
    points = _native.sweep_points(text, name, specs)
    if executor is None:
        count = 1 if shards is None else shards
        return SweepResult(_merge_csv(_sweep_shard(text, name, specs, full, i, count) for i in range(count)))
    count = min(points, 64) if shards is None else shards
    if count < 1:
        raise InputError(f"shards must be at least 1, found {count}")
    futures = [executor.submit(_sweep_shard, text, name, specs, full, i, count) for i in range(count)]
    return SweepResult(_merge_csv(f.result() for f in futures))


class _Document:
    """A command's JSON document: :attr:`document` (parsed) and
    :meth:`to_json` (its text)."""

    __slots__ = ("_json", "document")

    def __init__(self, text: str) -> None:
        """Wraps the document's JSON text."""
        self._json = text
        self.document: Dict[str, Any] = json.loads(text)

    def to_json(self) -> str:
        """The document as the command prints or writes it (without the
        final newline)."""
        return self._json


class BodeResult(_Document):
    """What :func:`bode` returns: the document of ``esosmc bode --json``
    (:attr:`document`, :meth:`to_json`), with each controller's responses as
    numpy arrays through :meth:`response`."""

    __slots__ = ()

    @property
    def omega(self) -> np.ndarray:
        """The frequencies (rad/s)."""
        return np.asarray(self.document["omega"], dtype=float)

    @property
    def controllers(self) -> List[Dict[str, Any]]:
        """One entry per controller and channel, as in the document."""
        return list(self.document["controllers"])


def bode(
    scenario: Union[Scenario, str, "os.PathLike[str]"],
    omega: Optional[Sequence[float]] = None,
    at: Optional[Sequence[float]] = None,
) -> BodeResult:
    """The frequency analysis of every controller on the scenario's own plant,
    beside the paper's nominal model (``esosmc bode``): at the frequencies
    ``omega`` (rad/s; default 200 points from 0.01 to 1000), linearised at the
    positions ``at`` (one per channel; default the initial positions)."""
    s = _scenario(scenario)
    omega_list = None if omega is None else [float(w) for w in omega]
    at_list = None if at is None else [float(a) for a in at]
    return BodeResult(s._native.bode(omega_list, at_list))


class TuneResult(_Document):
    """What :func:`tune` returns: the document of ``tune.json``
    (:attr:`document`, :meth:`to_json`), one entry per tuned controller in
    :attr:`controllers`, and the tuned values as a dict or DataFrame."""

    __slots__ = ()

    @property
    def controllers(self) -> List[Dict[str, Any]]:
        """Per controller: ``controller``, ``keys``, ``start``,
        ``start_objective``, ``best``, ``objective``, ``feasible``,
        ``evaluations``, ``history`` (``[evaluations, best score]`` after
        each generation of the winning restart), ``restart`` (the one that
        won) and ``restarts`` (``[restart, best score]`` of each)."""
        return list(self.document["controllers"])

    @property
    def best(self) -> Dict[str, Dict[str, float]]:
        """The tuned values: controller name -> key path -> value."""
        return {c["controller"]: dict(zip(c["keys"], c["best"])) for c in self.controllers}

    def history(self, controller: int = 0) -> np.ndarray:
        """Controller ``controller``'s convergence, an ``(n, 2)`` array of
        evaluations and best score so far."""
        return np.asarray(self.controllers[controller]["history"], dtype=float).reshape(-1, 2)

    def to_pandas(self) -> Any:
        """The rows of ``gains.csv`` (controller, key, start, tuned) as a
        DataFrame (needs pandas)."""
        rows = [
            {"controller": c["controller"], "key": k, "start": s, "tuned": b}
            for c in self.controllers
            for k, s, b in zip(c["keys"], c["start"], c["best"])
        ]
        return _pandas().DataFrame(rows, columns=["controller", "key", "start", "tuned"])


def tune(
    scenario: Union[Scenario, str, "os.PathLike[str]"],
    budget: Optional[int] = None,
    seed: Optional[int] = None,
    omega_c: Optional[float] = None,
    ratio: float = 5.0,
) -> TuneResult:
    """Tunes every controller the scenario's ``[tune]`` table names
    (``esosmc tune``): CMA-ES over the table's keys, ``budget`` evaluations
    per controller and restart (default: the table's, or 400) from ``seed``
    (default: the table's, or 1), ``restarts`` times (the table's, or 1; the
    best wins). ``omega_c`` starts from Gao's bandwidth rule
    (``--rule bandwidth --omega-c``, with ``ratio`` = ωo/ωc) instead of the
    file's values. The same seed gives the same result on any thread count.

    Raises :class:`InputError` for a bad file or table (before any work) and
    :class:`RunError` when a controller's best candidate still violates a
    constraint, with the command's messages.
    """
    s = _scenario(scenario)
    return TuneResult(_native.tune_document(s.to_toml(), s.name, budget, seed, omega_c, ratio))


class MonteCarloResult:
    """What :func:`montecarlo` returns: the study's ``samples.csv``
    (:attr:`samples_csv`, its rows as a DataFrame through :meth:`to_pandas`)
    and the document of its ``summary.json`` (:attr:`summary`,
    :meth:`to_json`), the bytes ``esosmc montecarlo --out DIR`` writes."""

    __slots__ = ("_json", "samples_csv", "summary")

    def __init__(self, samples_csv: str, summary_json: str) -> None:
        """Wraps the two files' text; built by :func:`montecarlo`."""
        self.samples_csv: str = samples_csv
        self._json = summary_json
        self.summary: Dict[str, Any] = json.loads(summary_json)

    def to_json(self) -> str:
        """``summary.json`` (without the final newline)."""
        return self._json

    @property
    def controllers(self) -> List[Dict[str, Any]]:
        """Per controller: ``samples``, ``failures``,
        ``probability_of_failure`` and per channel the percentiles
        (:attr:`percentiles`) of each metric."""
        return list(self.summary["controllers"])

    @property
    def percentiles(self) -> List[float]:
        """The percentiles the summary holds (5, 50, 95, 99)."""
        return list(self.summary["percentiles"])

    @property
    def rows(self) -> List[Dict[str, str]]:
        """One dict per sample, controller and channel (values as in the CSV)."""
        return list(csv.DictReader(io.StringIO(self.samples_csv)))

    def to_pandas(self) -> Any:
        """``samples.csv`` as a DataFrame (numbers parsed; needs pandas)."""
        return _pandas().read_csv(io.StringIO(self.samples_csv))


def _montecarlo_shard(
    text: str, name: str, samples: int, seed: int, full: bool, index: int, count: int
) -> str:
    """One shard of a Monte Carlo study (a module-level function, so any
    executor can pickle it): its ``samples.csv``, header included."""
    return _native.montecarlo_shard(text, name, samples, seed, full, index, count)


def montecarlo(
    scenario: Union[Scenario, str, "os.PathLike[str]"],
    samples: int,
    seed: int = 1,
    full: bool = False,
    executor: Optional[concurrent.futures.Executor] = None,
    shards: Optional[int] = None,
) -> MonteCarloResult:
    """Runs the scenario ``samples`` times with the keys of its
    ``[uncertainty]`` table drawn (``esosmc montecarlo --samples N --seed
    S``); sample ``i`` draws from the stream ``(seed, i)`` alone. ``full``
    adds every metric (``--full``). A failed sample is a row with its status,
    counted in the summary's probability of failure, not an error.

    With ``executor`` (any :class:`concurrent.futures.Executor`, such as a
    ``dask.distributed.Client``'s ``get_executor()``), the samples are split
    into ``shards`` shards (default: one per sample, at most 64) by the rule
    of ``--shard I/K``: shard ``i`` of ``K`` runs the contiguous block of
    samples ``floor(i*n/K) .. floor((i+1)*n/K)``; the shards are merged as
    ``esosmc merge`` merges them, into the same bytes as the run in one
    process. The study is validated here first, so bad input raises
    :class:`InputError` (the command's message) before any work is sent.
    """
    s = _scenario(scenario)
    text, name = s.to_toml(), s.name
    _native.montecarlo_runs(text, name, samples, seed, full)
    if executor is None:
        count = 1 if shards is None else shards
    else:
        count = min(samples, 64) if shards is None else shards
    if count < 1:
        raise InputError(f"shards must be at least 1, found {count}")
    args = (text, name, samples, seed, full)
    if executor is None:
        parts = [_montecarlo_shard(*args, i, count) for i in range(count)]
    else:
        futures = [executor.submit(_montecarlo_shard, *args, i, count) for i in range(count)]
        parts = [f.result() for f in futures]
    return MonteCarloResult(*_native.montecarlo_merge(*args, parts))


class ModelResult(_Document):
    """What :func:`model` returns: the document of ``esosmc model --json``
    (:attr:`document`, :meth:`to_json`) with its terms as numpy arrays."""

    __slots__ = ()

    @property
    def names(self) -> List[str]:
        """The joints (a URDF robot, in tree order) or channels (a plant)."""
        return list(self.document.get("joints", self.document.get("channels", [])))

    def _array(self, key: str) -> Optional[np.ndarray]:
        value = self.document.get(key)
        return None if value is None else np.asarray(value, dtype=float)

    @property
    def acceleration(self) -> np.ndarray:
        """The accelerations q̈ at the state (for a URDF robot
        ``M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q))``, without damping or friction)."""
        return np.asarray(self.document["acceleration"], dtype=float)

    @property
    def mass_matrix(self) -> Optional[np.ndarray]:
        """``M(q)`` (n × n), ``None`` for a plant without rigid-body terms."""
        return self._array("mass_matrix")

    @property
    def bias(self) -> Optional[np.ndarray]:
        """``C(q, q̇) q̇ + g(q)``, ``None`` for a plant without rigid-body terms."""
        return self._array("bias")

    @property
    def gravity(self) -> Optional[np.ndarray]:
        """``g(q)``, ``None`` for a plant without rigid-body terms."""
        return self._array("gravity")


def _floats(v: Optional[Sequence[float]]) -> Optional[List[float]]:
    """A sequence (or array) of numbers as a list of floats."""
    return None if v is None else [float(x) for x in np.asarray(v, dtype=float).ravel()]


def model(
    path_or_scenario: Union[Scenario, str, "os.PathLike[str]"],
    q: Optional[Sequence[float]] = None,
    dq: Optional[Sequence[float]] = None,
    tau: Optional[Sequence[float]] = None,
) -> ModelResult:
    """A model at one state (``esosmc model FILE --q … --dq … --tau …
    --json``): a URDF robot (a file named ``.urdf`` or whose text starts with
    ``<``): its joints and rigid-body terms ``M(q)``, ``C(q, q̇) q̇ + g(q)``,
    ``g(q)`` and ``q̈``; or a scenario's plant (a scenario file or
    :class:`Scenario`): its channels, dynamics and ``q̈`` (and the two-link
    arm's rigid-body terms). ``q``, ``dq``, ``tau`` hold one value per joint
    or channel (default zeros).

    Raises :class:`InputError` for a bad file or state and :class:`RunError`
    for an acceleration that is not finite, with the command's messages.
    """
    lists = (_floats(q), _floats(dq), _floats(tau))
    if isinstance(path_or_scenario, Scenario):
        s = path_or_scenario
        return ModelResult(_native.model_scenario(s.to_toml(), s.name, *lists))
    return ModelResult(_native.model_file(os.fspath(path_or_scenario), *lists))
