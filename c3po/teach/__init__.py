"""Phase 3's ground truth (paper Sec. IV-D): the taught-posture file, its importer and the
simulated teacher (docs/phase3.md)."""

from c3po.teach.format import FORMAT_VERSION, GroundTruth, load_ground_truth, save_ground_truth
from c3po.teach.frames import RobotFrames, wrist_head_errors
from c3po.teach.teacher import TeacherConfig, teach, teacher_quality

__all__ = [
    "FORMAT_VERSION", "GroundTruth", "RobotFrames", "TeacherConfig", "load_ground_truth",
    "save_ground_truth", "teach", "teacher_quality", "wrist_head_errors",
]  # fmt: skip
