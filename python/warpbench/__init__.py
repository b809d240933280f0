"""warpbench for Python: the natural human-to-robot motion mapping
(Pierce & Kuchenbecker 2012) over the same pure core as the command line.

Arrays are float64, C-contiguous, shape ``(n, 2)`` or ``(n, 3)``, metres.
See docs/python.md for a tour.
"""

from warpbench._warpbench import (
    HAS_RRD,
    SAMPLE_RATE_HZ,
    CaptureImportError,
    FitError,
    Mapping,
    Recording,
    RobotError,
    Study,
    StudyError,
    Validation,
    WarpbenchError,
    demo_study,
    fit,
    import_capture,
    load_study,
    task_report,
    warp_grid,
)

__all__ = [
    "HAS_RRD",
    "SAMPLE_RATE_HZ",
    "CaptureImportError",
    "FitError",
    "Mapping",
    "Recording",
    "RobotError",
    "Study",
    "StudyError",
    "Validation",
    "WarpbenchError",
    "demo_study",
    "fit",
    "import_capture",
    "load_study",
    "task_report",
    "warp_grid",
]
