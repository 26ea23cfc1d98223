"""Type stubs of ``quadl1._quadl1``, the native (PyO3) half of :mod:`quadl1`.

Every function runs the Rust in-process engine (``quad_sim``) with the GIL released. Every
refusal is an exception carrying the Rust message: ``ValueError`` for an argument the command
line would refuse, ``MemoryError`` for a run too long to hold in memory, ``TypeError`` for an
argument of the wrong type or an unknown keyword.
"""

from os import PathLike
from typing import Any, Literal, Sequence, TypedDict, overload

import numpy as np
import numpy.typing as npt
import pyarrow
from typing_extensions import Unpack

__all__ = [
    "design",
    "run",
    "threshold",
    "campaign_info",
    "campaign_effects",
    "campaign_run",
    "campaign_write",
    "campaign_chunk_len",
    "campaign_provenance",
    "COLUMNS",
    "PRESETS",
    "CONTROLLERS",
    "L1_DEFAULTS",
    "EFFECTS",
    "__version__",
]

__version__: str
COLUMNS: list[str]
"""The plant log's columns, in order: the header of ``bench run --csv``."""
PRESETS: list[str]
"""The scenario presets: hover, hover-fault, step, intermittent."""
CONTROLLERS: list[str]
"""The controllers: lqr, lqri, l1."""
L1_DEFAULTS: dict[str, float | str]
"""The L1 options' defaults by keyword (those of the command line's ``--l1-*`` flags)."""
EFFECTS: dict[str, float]
"""The plant effects' settings by name (the keys ``effects=`` takes, those of ``--effect``),
each with its published value (what ``published_effects=True`` starts from)."""

# <effects>
# The plant effects' settings, the keys of `effects=`, from the engine's table
# (quad_engine::plant::effects::EffectOption); checked by `cargo test -p quadl1`.
class _Effects(TypedDict, total=False):
    seed: float
    """seed of the noise and turbulence draws (each a pure function of seed, tick and channel), -. Published: ``0`` (any)."""
    noise_position: float
    """std. dev. of the white noise on each measured position X, Y, Z, m. Published: ``0.01`` (u-blox F9 RTK: 0.01 m + 1 ppm CEP)."""
    noise_velocity: float
    """std. dev. of the white noise on each measured body velocity U, V, W, m/s. Published: ``0.05`` (u-blox F9: velocity accuracy 0.05 m/s)."""
    noise_attitude: float
    """std. dev. of the white noise on each measured Euler angle, rad. Published: ``0.0087`` (Xsens MTi-30: roll/pitch 0.5 deg typical dynamic, 1 sigma RMS)."""
    noise_rate: float
    """std. dev. of the white noise on each measured body rate P, Q, R, rad/s. Published: ``0.00195`` (MPU-6000: 0.005 dps/sqrt(Hz) over the 500 Hz band of 1 kHz samples)."""
    noise_rate_bias_walk: float
    """random walk of the rate gyros' bias (per sqrt(s)), rad/s/sqrt(s). Published: ``0.0000388`` (RotorS IMU plugin default (ADIS16448))."""
    imu_rate: float
    """sample rate of the attitude and body rates: their noise is drawn at each sample and held to the next, Hz. Published: ``1000`` (MPU-6000: 1 kHz gyro output rate (noise_rate's band))."""
    gnss_rate: float
    """fix rate of the position and body velocity: their noise is drawn at each fix and held to the next, Hz. Published: ``10`` (u-blox ZED-F9P: UBX-CFG-RATE measRate 100 ms (10 Hz; at least 25 ms))."""
    rotor_tau: float
    """first-order lag from commanded to delivered squared voltage, all four rotors, s. Published: ``0.0125`` (RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s)."""
    rotor_tau_1: float
    """the lag of rotor 1 alone, s. Published: ``0.0125`` (RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s)."""
    rotor_tau_2: float
    """the lag of rotor 2 alone, s. Published: ``0.0125`` (RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s)."""
    rotor_tau_3: float
    """the lag of rotor 3 alone, s. Published: ``0.0125`` (RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s)."""
    rotor_tau_4: float
    """the lag of rotor 4 alone, s. Published: ``0.0125`` (RotorS and PX4 SITL motor models: timeConstantUp 0.0125 s)."""
    rotor_rate_limit: float
    """fastest change of a rotor's delivered squared voltage (0: none), V^2/s. Published: ``0`` (none: no published motor model has one)."""
    wind_speed: float
    """mean horizontal wind speed, m/s. Published: ``7.72`` (MIL-F-8785C: W20, the wind at 20 ft, for light turbulence)."""
    wind_from: float
    """where the mean wind blows from, degrees clockwise from north, deg. Published: ``0`` (any)."""
    turbulence: float
    """Dryden turbulence's W20 (wind speed at 20 ft; sigma_w = 0.1 W20; needs a mean wind), m/s. Published: ``7.72`` (MIL-F-8785C light turbulence: W20 = 15 knots)."""
    altitude: float
    """altitude that sets Dryden's length scales (low-altitude model, <= 304.8 m), m. Published: ``6.1`` (MIL-F-8785C: 20 ft, where W20 is given)."""
    drag_xy: float
    """mass-normalised linear drag on the air-relative body x and y velocity, 1/s. Published: ``0.15`` (PX4 EKF2 propeller drag default, EKF2_MCOEF = 0.15 1/s)."""
    drag_z: float
    """mass-normalised linear drag on the air-relative body z velocity, 1/s. Published: ``0`` (PX4 EKF2: none along z)."""
    gust_speed: float
    """peak speed of a 1-cosine gust along the mean wind, m/s. Published: ``0`` (off: a scenario's choice)."""
    gust_start: float
    """when the gust starts, s. Published: ``0`` (off: a scenario's choice)."""
    gust_length: float
    """how long the gust lasts, s. Published: ``0`` (off: a scenario's choice)."""
# </effects>

# <l1-options>
# The L1 options as keyword arguments, from the engine's table
# (quad_engine::control::design::L1Option); checked by `cargo test -p quadl1`.
class _L1Options(TypedDict, total=False):
    l1_k: float
    """Filter gain k of K = k I4 in H_D(s) = 1/s (section 4.2), rad/s; not published
    (docs/paper-notes.md); a positive number, at most 500 for a 1 ms step. Default: ``20``."""
    l1_gamma: float
    """Adaptation gain Gamma of the gradient laws, eqs. 31-35 (section 4.2: 1000); a positive
    number, at most 1000000 for a 1 ms step. Default: ``1000``."""
    l1_epsilon: float
    """Projection tolerance epsilon_p (eq. 66); not published; a positive number. Default:
    ``0.1``."""
    l1_theta1_max: float
    """Bound of each element of theta_1 (eq. 53: 40); a positive number. Default: ``40``."""
    l1_sigma1_max: float
    """Bound of each element of sigma_1 (eq. 53: 10); a positive number. Default: ``10``."""
    l1_theta2_max: float
    """Bound of each element of theta_2 (eq. 54: 2); a positive number. Default: ``2``."""
    l1_sigma2_max: float
    """Bound of each element of sigma_2 (eq. 54 prints 10; the text says B_20 = 1); a positive
    number. Default: ``10``."""
    l1_delta_min: float
    """Lower bound of each rotor-effectiveness estimate delta_hat_i (eq. 55: (0, 1]); not
    published; a number in (0, 1). Default: ``0.1``."""
    l1_lyapunov_q: float
    """Weight q of Q = q I12 in the Lyapunov equation for P (section 3.2; section 4.2: 1); a
    positive number. Default: ``1``."""
    l1_eta2m: str
    """Realisation of eta_2m = H_m^-1 H_um eta_2 (eq. 40): its DC gain, that gain behind a
    first-order low-pass of W rad/s, none, or H_m^-1 F H_um with F a low-pass of bandwidth W
    rad/s of the order each output needs; dc-gain, off, low-pass:W or filtered-inverse:W.
    Default: ``dc-gain``."""
    l1_discretisation: Literal["zoh", "euler"]
    """Predictor (eq. 29) over one 1 ms tick: exact zero-order hold or forward Euler; zoh or
    euler. Default: ``zoh``."""
    l1_adaptation: Literal["piecewise-constant", "gradient"]
    """Adaptation law: piecewise constant (sampled-data L1, Hovakimyan and Cao section 3.3) or
    the gradient laws of eqs. 31-35 as printed (forward Euler); piecewise-constant or gradient.
    Default: ``piecewise-constant``."""
# </l1-options>

_Controller = Literal["lqr", "lqri", "l1"]
_Preset = Literal["hover", "hover-fault", "step", "intermittent"]
_Swap = str | tuple[float, str]

def design(
    *,
    **l1: Unpack[_L1Options],
) -> dict[str, Any]:
    """The controller design, as ``controller design --json`` gives it.

    Every matrix (``A``, ``B_m``, ``Lambda``, ``B``, ``C``, ``K1``, ``Kg``, ``Kp``, ``Ki``,
    and under ``L1``: ``P``, ``B_um``, ``eta2m_gain``, ``predictor_Phi``, ``predictor_Gamma_m``,
    ``predictor_Gamma_um``) is a 2-D float64 numpy array; ``vehicle``, ``weights`` and
    ``L1.params`` are dicts; the rest are floats and strings.

    The keyword arguments are the L1 options (``_L1Options``; ``l1_k`` is ``--l1-k``, ...);
    their defaults are :data:`L1_DEFAULTS`.

    Raises:
        ValueError: an L1 option out of its range (the message names it) or a design the
            engine refuses, with the Rust message.
        TypeError: a keyword that is not an L1 option, or a value of the wrong type.
    """

@overload
def run(
    controller: _Controller = "lqri",
    scenario: _Preset | None = None,
    *,
    rotor: int = 1,
    delta: float = 0.4,
    at: float = 1.0,
    from_: float = 1.0,
    to: float = 3.0,
    duration: float = 20.0,
    swaps: Sequence[_Swap] | None = None,
    delay_ticks: int = 0,
    scenario_file: str | PathLike[str] | None = None,
    as_arrow: Literal[False] = False,
    effects: _Effects | None = None,
    published_effects: bool = False,
    **l1: Unpack[_L1Options],
) -> dict[str, npt.NDArray[Any]]:
    """One in-process run, as ``bench run`` runs it.

    Args:
        controller: the algorithm at t = 0 (``lqr``, ``lqri``, ``l1``).
        scenario: a preset (default ``hover-fault``); ``rotor``, ``delta``, ``at`` (hover-fault),
            ``from_`` and ``to`` (intermittent) and ``duration`` are its parameters, as
            ``--rotor`` ... ``--duration``.
        swaps: controller swaps, ``"SECONDS:ALGORITHM"`` (as ``--swap``) or
            ``(seconds, algorithm)``, any order, at most one per tick.
        delay_ticks: every command acts that many ticks late (the hover voltage before).
        scenario_file: a TOML scenario file instead of a preset (not both).
        as_arrow: return a ``pyarrow.Table`` instead of a dict.
        effects: plant effects beyond the paper (``_Effects``: sensor noise, rotor lag, wind),
            each setting's name to a number, as ``--effect NAME=VALUE``; set on the
            scenario's own (a scenario file's ``[effects]``, or none).
        published_effects: start from every setting's published value (:data:`EFFECTS`)
            instead, as ``--published-effects``.
        l1: the L1 options, as for :func:`design`.

    Returns:
        The plant log, one row per tick: a dict from each of :data:`COLUMNS` to a numpy
        array (float64; ``controller`` a str array), the same values bit for bit as
        ``bench run --csv`` writes.

    Raises:
        ValueError: anything the command line refuses, with the Rust message (a plant
            effect's names the setting).
        TypeError: an effect's value that is not a number.
        MemoryError: a run too long to hold in memory.
    """

@overload
def run(
    controller: _Controller = "lqri",
    scenario: _Preset | None = None,
    *,
    rotor: int = 1,
    delta: float = 0.4,
    at: float = 1.0,
    from_: float = 1.0,
    to: float = 3.0,
    duration: float = 20.0,
    swaps: Sequence[_Swap] | None = None,
    delay_ticks: int = 0,
    scenario_file: str | PathLike[str] | None = None,
    as_arrow: Literal[True],
    effects: _Effects | None = None,
    published_effects: bool = False,
    **l1: Unpack[_L1Options],
) -> pyarrow.Table: ...

def threshold(
    controller: _Controller = "lqri",
    *,
    rotor: int = 1,
    resolution: float = 0.001,
    duration: float = 20.0,
    delay_ticks: int = 0,
    effects: _Effects | None = None,
    published_effects: bool = False,
    **l1: Unpack[_L1Options],
) -> dict[str, Any]:
    """The deepest rotor fault tolerated from hover (section 5.1), as ``bench threshold --json``.

    Bisection on delta, each trial a run of ``duration`` seconds with the fault at 1 s, under
    the plant effects ``effects`` and ``published_effects`` (as for :func:`run`).

    Returns:
        A dict: ``controller``, ``rotor``, ``resolution``, ``stable`` (the smallest delta
        found stable), ``unstable`` (the largest found unstable, or None), ``physical_limit``,
        ``criteria`` and ``trials`` (a list of dicts: ``delta``, ``stable``, ``verdict``).

    Raises:
        ValueError: a bad rotor or resolution (outside (0, 0.5)), a run unstable even at
            delta = 1, a refused design, a refused plant effect; the Rust message.
    """

def campaign_info(text: str, origin: str = "campaign") -> dict[str, Any]:
    """Checks a campaign file's text (``origin`` names it in errors) and describes it: a dict
    with ``name``, ``duration`` and ``controllers`` (their labels, in the order cases cycle
    through them).

    Raises:
        ValueError: the campaign is refused; the message names the line and the field.
    """

def campaign_effects(
    text: str,
    origin: str = "campaign",
    effects: _Effects | None = None,
    published_effects: bool = False,
) -> str:
    """The campaign file's text with ``effects`` fixed in its ``[effects]`` table (each
    replacing the file's) and ``published = true`` if ``published_effects``: the text a
    results file's provenance then holds (written again by the TOML writer, comments lost).

    Raises:
        ValueError: a refused setting (the message names it), or the file's first fault.
    """

def campaign_run(
    text: str, origin: str, seed: int, start: int, stop: int, threads: int | None = None
) -> bytes:
    """Runs cases ``start..stop`` of the campaign in ``text`` under ``seed`` (the Rust
    ``quad_campaign::run_range``) on ``threads`` threads (None: every core), GIL released.

    Returns their rows in case order as an opaque chunk for :func:`campaign_write`.

    Raises:
        ValueError: the campaign is refused, or ``stop < start``.
        MemoryError: the rows of the range cannot be held.
    """

def campaign_write(
    chunks: list[bytes],
    path: str | PathLike[str],
    name: str | None = None,
    text: str | None = None,
    seed: int | None = None,
) -> int:
    """Writes the rows of ``chunks`` (in case order) to a Parquet file at ``path`` with the
    Rust writer: the schema of ``bench campaign --out``. Given the campaign's ``name`` and
    ``text`` and the ``seed``, the file's metadata names what produced it, as ``bench
    campaign``'s does (keys ``quad_campaign.name``, ``.seed``, ``.cases``, ``.file``).
    Returns the number of rows.

    Raises:
        ValueError: a chunk is not one, the cases do not follow one another, only some of
            ``name``, ``text`` and ``seed`` are given, or the file cannot be written.
    """

def campaign_chunk_len(chunk: bytes) -> int:
    """The number of rows in a chunk from :func:`campaign_run`."""

def campaign_provenance(path: str | PathLike[str]) -> dict[str, Any] | None:
    """What produced the results file at ``path`` (the Rust ``quad_campaign::read_provenance``):
    a dict with ``name``, ``seed``, ``cases`` and ``file`` (the campaign file's text), or None
    for a file written without them.

    Raises:
        ValueError: the file cannot be read as Parquet, or its metadata is incomplete.
    """
