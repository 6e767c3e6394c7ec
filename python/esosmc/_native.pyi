"""Type stubs of the extension module ``esosmc._native`` (the Rust side of the
package). The public names are re-exported by ``esosmc``."""

from typing import Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class InputError(ValueError):
    """Bad input: the command line's ``FILE:LINE: key`` message (its exit
    code 2)."""

class RunError(RuntimeError):
    """A failed run: diverged, not finite or stopped, naming when, where and
    why (exit code 1)."""

class ControlFault(RuntimeError):
    """A controller refused a sample (a measurement, reference or period that
    is not finite, or an overflow); its state is left as it was."""

class NativeScenario:
    """A validated scenario and the TOML text it was read from."""

    @staticmethod
    def load(path: str) -> "NativeScenario":
        """Reads and validates the file ``path``."""
    @staticmethod
    def from_toml(text: str, name: str) -> "NativeScenario":
        """Validates TOML text, named ``name`` in errors."""
    @staticmethod
    def from_json(json: str, name: str) -> "NativeScenario":
        """Validates a table given as JSON text."""
    def with_key(self, key: str, json: str) -> "NativeScenario":
        """A copy with ``key`` (a sweep key path) set to the JSON value."""
    @property
    def text(self) -> str:
        """The TOML text."""
    @property
    def name(self) -> str:
        """The name errors give the scenario."""
    @property
    def scenario_name(self) -> str:
        """The scenario's own ``name``."""
    def run(self, mode: str) -> Tuple[str, List[str], Optional[npt.NDArray[np.float64]]]:
        """Runs every controller (``mode``: ``all``, ``metrics``,
        ``tracking``): the metrics JSON, the time-series column names, the
        ``(columns, samples)`` array."""
    def bode(self, omega: Optional[List[float]] = None, at: Optional[List[float]] = None) -> str:
        """The frequency analysis as JSON text."""

def sweep_points(text: str, name: str, specs: List[str]) -> int:
    """Validates a sweep's grid: its number of points."""

def sweep_shard(text: str, name: str, specs: List[str], full: bool, index: int, count: int) -> str:
    """Shard ``index`` of ``count`` of a sweep, as CSV (header included)."""

def tune_document(
    text: str,
    name: str,
    budget: Optional[int] = None,
    seed: Optional[int] = None,
    omega_c: Optional[float] = None,
    ratio: float = 5.0,
) -> str:
    """``esosmc tune``: the document of ``tune.json`` as JSON text."""

def montecarlo_runs(text: str, name: str, samples: int, seed: int, full: bool) -> int:
    """Validates a Monte Carlo study: its number of runs."""

def montecarlo_shard(
    text: str, name: str, samples: int, seed: int, full: bool, index: int, count: int
) -> str:
    """Shard ``index`` of ``count`` of a Monte Carlo study: its ``samples.csv``."""

def montecarlo_merge(
    text: str, name: str, samples: int, seed: int, full: bool, parts: List[str]
) -> Tuple[str, str]:
    """The shards merged: the study's ``samples.csv`` and ``summary.json`` text."""

def model_file(
    path: str,
    q: Optional[List[float]] = None,
    dq: Optional[List[float]] = None,
    tau: Optional[List[float]] = None,
) -> str:
    """``esosmc model FILE --json`` of a URDF or scenario file, as JSON text."""

def model_scenario(
    text: str,
    name: str,
    q: Optional[List[float]] = None,
    dq: Optional[List[float]] = None,
    tau: Optional[List[float]] = None,
) -> str:
    """``esosmc model --json`` of a scenario's plant, as JSON text."""

def core_sequence(
    kind: str,
    params: List[float],
    precision: str,
    y: npt.NDArray[np.float64],
    r: npt.NDArray[np.float64],
    dt: float,
) -> npt.NDArray[np.float64]:
    """The test oracle: ``u_k`` of the core's law stepped in a Rust loop."""

class _Controller:
    """What every controller shares."""

    def update(
        self, y: float, r: float, dr: float = 0.0, ddr: float = 0.0, dt: Optional[float] = None
    ) -> float:
        """One sample of the single channel: measurement ``y``, reference
        ``r``, ``ṙ``, ``r̈``, period ``dt`` (default: the controller's); the
        control input ``u``. Raises :class:`ControlFault` (state unchanged)
        on a non-finite sample."""
    def update_many(
        self,
        y: npt.NDArray[np.float64],
        r: npt.NDArray[np.float64],
        dr: Optional[npt.NDArray[np.float64]] = None,
        ddr: Optional[npt.NDArray[np.float64]] = None,
        dt: Optional[float] = None,
    ) -> npt.NDArray[np.float64]:
        """One sample of every channel (arrays of one value per channel): ``u``
        per channel. All or nothing: on a fault no state changes."""
    @property
    def terms(self) -> Dict[str, float]:
        """The terms of the last update of channel 0 (empty before it)."""
    def channel_terms(self, channel: int) -> Dict[str, float]:
        """The terms of the last update of ``channel``."""
    def reset(self) -> None:
        """Every channel back to its zero state."""
    @property
    def channels(self) -> int:
        """The number of channels."""
    @property
    def dt(self) -> float:
        """The sample period (s)."""
    @property
    def precision(self) -> str:
        """``"f64"`` or ``"f32"``."""

class SlidingMode(_Controller):
    """The ESO-based SMC (PD surface) or, with ``c2``, ESO-based PIDSMC law:
    ``u = (ū − x̂3) / b0`` (eq 37), the observer of eqs 6-8 and 21."""

    def __init__(
        self,
        *,
        observer_bandwidth: float,
        c1: float,
        k: float,
        dt: float,
        c2: Optional[float] = None,
        eps_o: float = 1.0,
        eps_c: float = 1.0,
        b0: float = 1.0,
        channels: int = 1,
        precision: str = "f64",
    ) -> None:
        """The law with the scenario keys' names; raises :class:`InputError`
        for a refused gain."""

class Pid(_Controller):
    """PID with a filtered derivative and anti-windup,
    ``u = clamp(kp ε + I + kd (ε − f)/Tf, −limit, limit)``, ``ε = r − y``."""

    def __init__(
        self,
        *,
        kp: float,
        ki: float,
        kd: float,
        derivative_filter_s: float,
        dt: float,
        anti_windup_gain: float = 0.0,
        output_limit: Optional[float] = None,
        channels: int = 1,
        precision: str = "f64",
    ) -> None:
        """The law with the scenario keys' names."""

class Adrc(_Controller):
    """Second-order linear ADRC, ``u = (ωc²(r − x̂1) + 2ωc(ṙ − x̂2) + r̈ − x̂3)/b0``."""

    def __init__(
        self,
        *,
        observer_bandwidth: float,
        controller_bandwidth: float,
        dt: float,
        b0: float = 1.0,
        channels: int = 1,
        precision: str = "f64",
    ) -> None:
        """The law with the scenario keys' names."""
