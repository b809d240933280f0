"""Type stubs of the compiled module (see the docstrings there)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

HAS_RRD: bool
SAMPLE_RATE_HZ: float

class WarpbenchError(Exception): ...
class StudyError(WarpbenchError): ...
class FitError(WarpbenchError): ...
class RobotError(WarpbenchError): ...
class CaptureImportError(WarpbenchError): ...

FloatArray = npt.NDArray[np.float64]

class Mapping:
    @property
    def model(self) -> str: ...
    @property
    def dims(self) -> int: ...
    @property
    def parameters(self) -> Dict[str, float]: ...
    @property
    def ci95(self) -> Optional[Dict[str, Tuple[float, float]]]: ...
    def apply(self, points: FloatArray) -> FloatArray: ...
    def to_json(self) -> str: ...
    @classmethod
    def from_json(cls, text: str) -> "Mapping": ...

def fit(
    human: FloatArray,
    robot: FloatArray,
    model: str = "affine",
    segment_s: Optional[float] = None,
    rate_hz: float = 120.0,
    human_arm_m: Optional[float] = None,
    robot_arm_m: Optional[float] = None,
    allow_reflection: bool = False,
    ci: bool = False,
    resamples: int = 1000,
    block_s: float = 2.0,
    seed: int = 0,
) -> Mapping: ...

class Recording:
    @property
    def name(self) -> str: ...
    @property
    def subject(self) -> str: ...
    @property
    def motion(self) -> str: ...
    @property
    def viewing(self) -> str: ...
    @property
    def human_arm_m(self) -> float: ...
    @property
    def robot_arm_m(self) -> float: ...
    @property
    def offset_samples(self) -> int: ...
    @property
    def pairs(self) -> Tuple[FloatArray, FloatArray, npt.NDArray[np.uint32]]: ...

class Validation:
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...
    def table(self) -> Dict[str, Union[List[Any], FloatArray]]: ...

class Study:
    @property
    def dims(self) -> int: ...
    @property
    def subjects(self) -> List[str]: ...
    @property
    def recordings(self) -> List[Recording]: ...
    def validate(
        self,
        segment_s: Optional[float] = None,
        centred: bool = True,
        ci: bool = False,
        resamples: int = 1000,
        block_s: float = 2.0,
        seed: int = 0,
    ) -> Validation: ...
    def retest(self, segment_s: Optional[float] = None) -> Dict[str, Any]: ...
    def to_rrd(
        self,
        path: Union[str, "os.PathLike[str]"],
        subject: Optional[str] = None,
        segment_s: Optional[float] = None,
        rate_hz: float = 10.0,
        ci: bool = False,
        resamples: int = 1000,
        block_s: float = 2.0,
        seed: int = 0,
    ) -> Dict[str, Any]: ...
    def inspect(self) -> Dict[str, Any]: ...
    def task(
        self,
        model: str = "all",
        test: int = 3,
        subject: str = "all",
        seed: int = 9241,
        segment_s: float = 0.5,
        targets: int = 13,
        amplitudes_m: List[float] = ...,
        widths_m: List[float] = ...,
        dwell_s: float = 0.3,
        timeout_s: float = 6.0,
        trials: bool = False,
        urdf: Optional[Union[str, "os.PathLike[str]"]] = None,
        base_link: Optional[str] = None,
        tip_link: Optional[str] = None,
        tool_offset_m: Optional[Tuple[float, float, float]] = None,
        plane_origin_m: Optional[Tuple[float, float, float]] = None,
        centre_m: Optional[Tuple[float, float]] = None,
    ) -> Dict[str, Any]: ...

def load_study(
    path: Union[str, "os.PathLike[str]"],
    dims: int = 2,
    trim: str = "fixed",
    trim_start_s: float = 20.0,
    trim_end_s: float = 2.0,
    cache: bool = True,
    skip_bad: bool = False,
) -> Study: ...
def demo_study(
    dims: int = 2,
    trim: str = "fixed",
    trim_start_s: float = 20.0,
    trim_end_s: float = 2.0,
) -> Study: ...
def warp_grid(
    mapping: Mapping,
    spacing_m: float = 0.05,
    extent_m: Optional[Tuple[float, float, float, float]] = None,
) -> Tuple[FloatArray, FloatArray]: ...
Marker = Union[str, Tuple[float, float, float]]

def import_capture(
    human: Union[str, "os.PathLike[str]"],
    robot: Union[str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    subject: str,
    motion: str,
    viewing: str,
    shoulder: Marker,
    medial: Marker,
    hand: List[str] = ...,
    elbow: Optional[str] = None,
    up: str = "+z",
    human_topic: Optional[str] = None,
    human_frame: Optional[str] = None,
    rigid_body: Optional[str] = None,
    robot_topic: Optional[str] = None,
    robot_frame: Optional[str] = None,
    robot_base: Optional[str] = None,
    robot_joints: Optional[Tuple[str, str]] = None,
    robot_links_m: Tuple[float, float] = (0.5, 0.321),
    robot_origin_m: Tuple[float, float, float] = (0.0, 0.0, 0.0),
    robot_axes: str = "rep103",
    human_arm_m: Optional[float] = None,
    robot_arm_m: Optional[float] = None,
    force: bool = False,
) -> "os.PathLike[str]": ...

def task_report(
    paths: Sequence[Union[str, "os.PathLike[str]"]],
    trials: bool = False,
) -> Dict[str, Any]: ...
