# Type stubs of the native module (python/src/lib.rs). Use the wrappers in
# driveby/__init__.py: they normalise arguments as pywt and the CLI do.
from typing import Any, Dict, List

import numpy as np
import numpy.typing as npt

__version__: str

def cwt_f32(
    data: npt.NDArray[np.float32],
    scales: npt.NDArray[np.float64],
    wavelet: str,
    precision: int,
    backend: str,
    part: str = "re",
) -> npt.NDArray[np.float32]: ...
def cwt_f64(
    data: npt.NDArray[np.float64],
    scales: npt.NDArray[np.float64],
    wavelet: str,
    precision: int,
    backend: str,
    part: str = "re",
) -> npt.NDArray[np.float64]: ...
def central_frequency(wavelet: str, precision: int) -> float: ...
def wavelists() -> List[str]: ...
def is_complex(wavelet: str) -> bool: ...
def modes_json(argv: List[str]) -> str: ...
def simulate(argv: List[str]) -> Dict[str, npt.NDArray[np.float64]]: ...
def run(argv: List[str]) -> Dict[str, Any]: ...
def study_name(path: str) -> str: ...
