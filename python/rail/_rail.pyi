"""Type stubs of the native module rail._rail (see rail/__init__.py).

SI units throughout; speeds in m/s. Dict results use the variable names of
the CLI's --npz/--mat files (docs/export.md): numpy arrays for arrays,
float/complex/str for scalars, list[str] for lists of names.
"""

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Arrays = Dict[str, Any]

class ModelError(ValueError):
    """An error in a model file or parameter, with its place in the file."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    message: str

class RailError(RuntimeError):
    """An analysis that cannot be done; the message says what was expected."""

class ProfileError(ValueError):
    """A wheel or rail profile that cannot be read, with its place in the file
    (`line`, `column` None when the error has no place, `file` None for a
    name that is neither a file nor a built-in)."""

    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    message: str

# A number in SI units, or a string with a unit ("1435mm", "63.8kN") or,
# where the docstring says so, a parameter name or a slope ("1:40").
Quantity = Union[float, str]

class Model:
    """A vehicle model compiled once; immutable, picklable."""

    @staticmethod
    def load(path_or_builtin: str) -> "Model": ...
    @staticmethod
    def from_toml(text: str, file: str = "<string>") -> "Model": ...
    @staticmethod
    def builtin() -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def description(self) -> Optional[str]: ...
    @property
    def dofs(self) -> List[str]: ...
    @property
    def inputs(self) -> List[str]: ...
    @property
    def outputs(self) -> List[str]: ...
    @property
    def parameters(self) -> Dict[str, Dict[str, Any]]: ...
    @property
    def overrides(self) -> List[Tuple[str, float]]: ...
    def with_params(self, **params: Quantity) -> "Model": ...
    def matrices(self, speed: float) -> Arrays: ...
    def modes(self) -> Arrays: ...
    def damped(self, speed: float) -> Arrays: ...
    def stability(
        self,
        speeds: Optional[Sequence[float]] = None,
        tolerance: Optional[float] = None,
        shapes_at: Optional[Sequence[float]] = None,
    ) -> Arrays:
        """Root locus and critical speed as `rail stability --json`:
        `tracks` (`eigenvalue`: n_v x 2n complex, one column per tracked
        branch; `label`), `intervals`, `hunting_mode`, `least_damped`,
        `shapes_at` (every mode with its shape at `shapes_at` [m/s])."""
    def critical_speed(
        self, speeds: Optional[Sequence[float]] = None, tolerance: Optional[float] = None
    ) -> Optional[float]: ...
    def frf(
        self, speed: float, output: str, freqs: Sequence[float], input: Optional[str] = None
    ) -> npt.NDArray[np.complex128]: ...
    def response(
        self,
        psd: str,
        speed: float,
        output: Optional[str] = None,
        f_min: float = 0.1,
        f_max: float = 50.0,
        points: int = 2000,
        spacing: str = "log",
        refine: float = 1.0,
        formula: str = "exact",
        method: str = "modal",
        input: str = "alignment",
    ) -> Arrays: ...
    def sweep(
        self,
        psd: str,
        speeds: Sequence[float],
        output: Optional[str] = None,
        f_min: float = 0.1,
        f_max: float = 50.0,
        points: int = 2000,
        spacing: str = "log",
        refine: float = 1.0,
        formula: str = "exact",
        method: str = "modal",
        input: str = "alignment",
    ) -> Arrays: ...
    def sensitivity(self, of: str = "modes", speeds: Optional[Sequence[float]] = None) -> Arrays: ...
    def hunting(
        self,
        start: float,
        end: float,
        ramp_rate: float = ...,
        disturbance: float = 3e-3,
        window: float = 2.0,
        threshold: float = 0.1,
        mu: Optional[float] = None,
        contact_half_distance: Optional[Quantity] = None,
        normal_load: Optional[Quantity] = None,
        flange_clearance: Optional[Quantity] = None,
        flange_stiffness: Optional[Quantity] = None,
        rtol: float = 1e-4,
        atol: float = 1e-7,
    ) -> Arrays: ...
    def statespace(self, speed: float, outputs: Optional[Sequence[str]] = None) -> Arrays: ...
    def simulate(
        self,
        speed: float,
        psd: str = "fra5-alignment",
        length: float = 2000.0,
        seed: int = 1,
        amplitudes: str = "deterministic",
        outputs: Union[None, str, Sequence[str]] = None,
        rate: float = 1000.0,
        f_min: float = 0.1,
        f_max: float = 50.0,
        start: str = "periodic",
        nonlinear: bool = False,
        mu: Optional[float] = None,
        contact_half_distance: Optional[Quantity] = None,
        normal_load: Optional[Quantity] = None,
        flange_clearance: Optional[Quantity] = None,
        flange_stiffness: Optional[Quantity] = None,
        rtol: float = 1e-4,
        atol: float = 1e-7,
    ) -> Arrays:
        """Time-domain run on a synthesized track, as `rail simulate`: speed
        [m/s], length [m], rate [Hz]; `nonlinear=True` with `mu` for the
        nonlinear contact (`contact_half_distance` [m] and `normal_load` [N]
        default to the parameters `l_0`, `N_w`; flange with both
        `flange_clearance` [m] and `flange_stiffness` [N/m]). Returns the
        `rail simulate --npz` arrays (`t_s`, `history`, `channels`, `rms`,
        `peak`, `u`, `du`, `n_mv`, ...), one array per channel named as the
        CSV column (`c.y_displacement`, ...), `path`, and for nonlinear runs
        `nonlinear_steps`, `nonlinear_rejected`, `nonlinear_seconds`."""
    def study(
        self,
        vary: Mapping[str, Union[str, Sequence[float]]],
        of: str = "critical_speed",
        sample: str = "grid",
        n: int = 100,
        seed: int = 1,
        speeds: Optional[Sequence[float]] = None,
        tolerance: Optional[float] = None,
        speed: Optional[float] = None,
        psd: str = "fra5-alignment",
        output: str = "c.y",
        gradient: bool = False,
        jobs: int = 0,
    ) -> Arrays: ...

class Track:
    """A one-sided track irregularity spectrum."""

    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def constants_verified(self) -> bool: ...
    @property
    def range_cycles(self) -> Optional[Tuple[float, float]]: ...
    def psd(self, n: Sequence[float]) -> List[float]: ...
    def temporal_psd(self, f: Sequence[float], speed: float) -> List[float]: ...
    def band_rms(self, n1: float, n2: float) -> float: ...
    def table(self, n1: Optional[float] = None, n2: Optional[float] = None) -> Arrays: ...

def track(name: str) -> Track: ...
def contact(
    wheel: str = "s1002",
    rail: str = "uic60",
    gauge: Optional[Quantity] = None,
    gauge_height: Optional[Quantity] = None,
    inclination: Optional[Quantity] = None,
    rail_cant: Optional[Quantity] = None,
    back_to_back: Optional[Quantity] = None,
    flange_back: Optional[Quantity] = None,
    radius: Optional[Quantity] = None,
    amplitude: Optional[Quantity] = None,
    amplitudes: Optional[Sequence[Quantity]] = None,
    shift: Optional[Quantity] = None,
    points: int = 2001,
    smoothing: float = 0.0,
    mirror_y: bool = False,
    unit: Optional[Quantity] = None,
) -> Arrays:
    """Wheel-rail contact geometry as `rail contact --json`, lengths in m
    (numbers in m or strings with a unit; None: the CLI's defaults, gauge
    1435mm, gauge_height 14mm, inclination 1:40, back_to_back 1360mm,
    flange_back -70mm, radius 460mm, amplitude 3mm, shift 12mm, amplitudes
    1..6 mm): per shift `y_m`, `delta_r_m`, `roll_rad`, `axle_z_m`,
    `contact_angle_left/right_rad`, `wheel_u_*_m`, `rail_v_*_m`; the jumps
    `jump_*`; per amplitude `amplitudes_m`, `conicity_en15302`,
    `conicity_regression`, `conicity_harmonic`, `wavelength_m`,
    `conicity_errors`; at `amplitude_m`: `lambda_e`, `sigma`, `epsilon`,
    `delta_0_rad`, `k_grav_per_load_per_m`, `l0_m`, `r0_m`."""
def profile_names() -> List[str]: ...
def track_names() -> List[str]: ...
