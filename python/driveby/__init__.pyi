# Type stubs of the public API (driveby/__init__.py has the docstrings).
import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
__all__: List[str]

_Path = Union[str, "os.PathLike[str]"]
_Number = Union[int, float, np.integer, np.floating]
# A wavelet name, or a pywt.ContinuousWavelet (pywt is not a dependency).
_Wavelet = Union[str, Any]

def wavelist() -> List[str]: ...
def central_frequency(wavelet: _Wavelet, precision: int = 12) -> float: ...
def cwt(
    data: npt.ArrayLike,
    scales: npt.ArrayLike,
    wavelet: _Wavelet = "morl",
    sampling_period: float = 1.0,
    method: str = "conv",
    axis: int = -1,
    *,
    precision: int = 12,
    backend: str = "cpu",
) -> Tuple[np.ndarray, npt.NDArray[np.float64]]: ...
def modes(
    **options: Union[_Number, str, bool, Sequence[Union[_Number, str]], None]
) -> Dict[str, Any]: ...
def simulate(
    **options: Union[_Number, str, bool, _Path, Sequence[Union[_Number, str, _Path]], None]
) -> Dict[str, npt.NDArray[np.float64]]: ...
def run(
    study: _Path,
    out: Optional[_Path] = None,
    backend: str = "auto",
    progress: Any = False,
    **options: Union[_Number, str, bool, _Path, None],
) -> Dict[str, Any]: ...

class Results:
    path: str
    manifest: Dict[str, Any]
    study: str
    study_sha256: str
    program: Optional[str]
    backend: Optional[str]
    scenarios: List[str]
    summary: Any
    montecarlo: Any
    pod: Any
    passes: Any
    runs: Any
    def __init__(self, path: _Path, study: Optional[_Path] = None) -> None: ...
    def result(self, scenario: Union[str, int]) -> Dict[str, Any]: ...
    def map_axes(self, scenario: Union[str, int]) -> Dict[str, Any]: ...
    def maps(
        self, scenario: Union[str, int] = 0, channel: Optional[str] = None, kind: str = "dw"
    ) -> Any: ...

def load(out_dir: _Path, study: Optional[_Path] = None) -> Results: ...

def plot_map(
    results: Results,
    scenario: Union[str, int] = 0,
    channel: Optional[str] = None,
    kind: str = "dw",
    x: str = "time",
    ax: Any = None,
) -> Any: ...
def plot_detection(
    results: Results, scenario: Union[str, int] = 0, indicator: Optional[str] = None, ax: Any = None
) -> Any: ...
def plot_pod(
    results: Results,
    channel: Optional[str] = None,
    indicator: Optional[str] = None,
    passes: Optional[int] = None,
    where: Optional[Dict[str, Any]] = None,
    ax: Any = None,
) -> Any: ...

class Study:
    name: str
    sha256: str
    path: Optional[str]
    base_dir: str
    def __init__(self, spec: Dict[str, Any], base_dir: _Path = ".") -> None: ...
    @classmethod
    def from_toml(cls, path: _Path) -> "Study": ...
    def to_toml(self) -> str: ...
    def check(self, **options: Any) -> Dict[str, Any]: ...
    def run(
        self,
        out: Optional[_Path] = None,
        backend: str = "auto",
        progress: Any = False,
        **options: Any,
    ) -> Any: ...
