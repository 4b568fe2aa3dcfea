"""Motion-capture readers (BVH, ASF/AMC) on real clips (tests/data/mocap/README.md): the mapping
to the Kinect joints, the handedness through ``c3po retarget``, and one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from c3po.cli import main
from c3po.data.asf_amc import find_asf, read_amc
from c3po.data.bvh import read_bvh
from c3po.data.kinect_map import read_mocap, to_kinect
from c3po.data.mocap_set import load_mocap_set
from c3po.data.prepared import load_prepared
from c3po.data.recording import read_bodies, read_recording
from c3po.data.skeleton import FPS, JOINT
from c3po.utils.errors import C3POError, InputFileError

MOCAP = Path(__file__).resolve().parent / "data" / "mocap"
CMU_BVH = MOCAP / "131_01_start.bvh"
DAZ_BVH = MOCAP / "cmu_daz_salsa_12_clip.bvh"
CMU_AMC = MOCAP / "01_11_clip.amc"
HDM_AMC = MOCAP / "HDM_bk_hopBothLegs1hops_020_120.amc"


def _length(j: np.ndarray, a: str, b: str) -> float:
    return float(np.linalg.norm(j[:, JOINT[a]] - j[:, JOINT[b]], axis=-1).mean())


@pytest.mark.parametrize(
    ("path", "naming", "rate"),
    [(CMU_BVH, "cmu-3dsmax", 60.0), (DAZ_BVH, "cmu-daz", 60.0), (CMU_AMC, "cmu-asf", 120.0),
     (HDM_AMC, "cmu-asf", 120.0)],
)  # fmt: skip
def test_reader_maps_a_human_skeleton(path: Path, naming: str, rate: float) -> None:
    joints, frames, info = read_mocap(path)
    assert info["naming"] == naming and info["up"] == "y"
    assert info["source_fps"] == pytest.approx(rate, rel=1e-4)
    # resampled to 30 Hz over the clip's duration
    source = len(read_amc(path).positions if path.suffix == ".amc" else read_bvh(path).positions)
    assert len(joints) == int((source - 1) / rate * FPS + 1e-3) + 1
    assert np.allclose(np.diff(frames), rate / FPS, rtol=1e-4)
    assert np.isfinite(joints).all()
    for side in ("Left", "Right"):
        assert 0.2 <= _length(joints, f"Shoulder{side}", f"Elbow{side}") <= 0.4
        assert 0.18 <= _length(joints, f"Elbow{side}", f"Wrist{side}") <= 0.35
        assert 0.3 <= _length(joints, f"Hip{side}", f"Knee{side}") <= 0.55
        assert 0.3 <= _length(joints, f"Knee{side}", f"Ankle{side}") <= 0.55
    assert 0.2 <= _length(joints, "ShoulderLeft", "ShoulderRight") <= 0.55
    # standing in front of the camera, about 3 m away, head above the pelvis
    assert 2.0 < joints[:, JOINT["SpineBase"], 2].mean() < 4.0
    assert (joints[:, JOINT["Head"], 1] > joints[:, JOINT["SpineBase"], 1]).all()
    rec = read_recording(path)
    assert rec.fps == FPS and np.allclose(rec.joints, joints) and not rec.bridged.any()
    bodies = read_bodies(path)  # as `c3po data show` draws it
    assert len(bodies) == len(joints) and np.allclose(bodies[0][0], joints[0])


def test_units_and_asf_lookup() -> None:
    auto = read_mocap(CMU_BVH)[0]
    assert np.allclose(read_mocap(CMU_BVH, units="cmu")[0], auto)
    assert find_asf(CMU_AMC).name == "01.asf"  # CMU: NN.asf for NN_MM.amc
    assert find_asf(HDM_AMC).name == "HDM_bk.asf"  # HDM05: the actor's skeleton
    with pytest.raises(C3POError, match="--units: one of"):
        read_mocap(CMU_BVH, units="furlong")


def test_left_is_left_as_in_the_synthetic_data() -> None:
    """A performer facing the camera has the left shoulder on the camera's -x side, in the
    synthetic generator's camera space and in a mapped mocap clip alike (on average over the
    clip, which the mapping turns to face the camera)."""
    from c3po.data.synth import generate_scene

    scene = next(s for s in (generate_scene("cheer_up", i) for i in range(8))
                 if abs(s.meta["view_deg"]) < 20)  # fmt: skip
    for joints in (scene.clean, read_mocap(CMU_AMC)[0], read_mocap(DAZ_BVH)[0]):
        across = joints[:, JOINT["ShoulderLeft"]] - joints[:, JOINT["ShoulderRight"]]
        up = joints[:, JOINT["SpineShoulder"]] - joints[:, JOINT["SpineBase"]]
        assert np.cross(across, up)[:, 2].mean() < 0  # facing the camera (-z)
        assert across[:, 0].mean() < 0


@pytest.mark.parametrize("path", [CMU_AMC, DAZ_BVH])
def test_raised_left_hand_raises_the_robots_left_arm(path: Path, tmp_path: Path) -> None:
    joints = read_recording(path).joints
    lift = joints[:, JOINT["WristLeft"], 1] - joints[:, JOINT["ShoulderLeft"], 1]
    frame = int(np.argmax(lift))  # the left wrist at its highest over the shoulder
    assert lift[frame] > 0.05
    assert joints[frame, JOINT["WristRight"], 1] < joints[frame, JOINT["ShoulderRight"], 1]
    out = tmp_path / "x.npz"
    assert main(["retarget", str(path), "--robot", "nao", "--method", "analytic",
                 "--out", str(out)]) == 0  # fmt: skip
    traj = np.load(out)
    names = list(traj["joint_names"])
    q = traj["q"][frame]
    left, right = q[names.index("LShoulderPitch")], q[names.index("RShoulderPitch")]
    # NAO: shoulder pitch 0 holds the arm forward level, negative raises it
    assert left < 0.2 and left < right - 0.5


def test_retarget_cmu_bvh_writes_the_files_and_the_video(tmp_path: Path) -> None:
    out, video = tmp_path / "nao.json", tmp_path / "nao.mp4"
    assert main(["retarget", str(CMU_BVH), "--robot", "nao", "--out", str(out),
                 "--video", str(video), "--video-size", "320x180"]) == 0  # fmt: skip
    assert out.stat().st_size > 0 and video.stat().st_size > 0


def _renamed_bvh(folder: Path) -> tuple[Path, Path, dict[str, str]]:
    """The CMU clip with its joints renamed (an unknown skeleton), the joint map that maps it
    back, and that map's table."""
    folder.mkdir(parents=True, exist_ok=True)
    renamed = folder / "renamed.bvh"
    text = CMU_BVH.read_text()
    for name in ("Hips", "lowerneck", "Head", "Shoulder", "Elbow", "Wrist", "Hip", "Knee",
                 "Ankle"):  # fmt: skip
        text = text.replace(f"{name}\n", f"{name}_x\n")
    renamed.write_text(text)
    table = {"SpineBase": "Hips_x", "SpineShoulder": "lowerneck_x", "Head": "Head_x"}
    for side in ("Left", "Right"):
        table.update({f"Shoulder{side}": f"{side}Shoulder_x", f"Elbow{side}": f"{side}Elbow_x",
                      f"Wrist{side}": f"{side}Wrist_x", f"Hip{side}": f"{side}Hip_x",
                      f"Knee{side}": f"{side}Knee_x", f"Ankle{side}": f"{side}Ankle_x"})  # fmt: skip
    yaml_file = folder.parent / "map.yaml"
    yaml_file.write_text("".join(f"{k}: {v}\n" for k, v in table.items()))
    return renamed, yaml_file, table


def test_joint_map_maps_an_unknown_skeleton(tmp_path: Path) -> None:
    renamed, yaml_file, table = _renamed_bvh(tmp_path / "clips")
    with pytest.raises(InputFileError, match=r"unknown skeleton .*--joint-map FILE\.yaml"):
        read_mocap(renamed)
    mapped = read_mocap(renamed, joint_map=yaml_file)[0]
    reference = read_mocap(CMU_BVH)[0]
    for name in table:
        assert np.allclose(mapped[:, JOINT[name]], reference[:, JOINT[name]], atol=0.05)


def test_folder_commands_take_the_joint_map(tmp_path: Path, capsys) -> None:
    """``c3po data import`` and ``c3po data prepare`` read a folder of an unknown skeleton
    with ``--joint-map`` as ``retarget`` reads one file; without it, the one-line error that
    names the option, and nothing written."""
    renamed, yaml_file, _ = _renamed_bvh(tmp_path / "clips")
    folder, out = renamed.parent, tmp_path / "set.npz"
    assert main(["data", "import", str(folder), "--out", str(out)]) == 2
    assert "--joint-map FILE.yaml" in capsys.readouterr().err and not out.exists()
    assert main(["data", "import", str(folder), "--out", str(out),
                 "--joint-map", str(yaml_file)]) == 0  # fmt: skip
    imported = load_mocap_set(out).clips[0].joints
    reference = read_mocap(CMU_BVH)[0]
    assert imported.shape == reference.shape
    # the same arms (a set may place the body elsewhere in the camera frame)
    for a, b in (("ShoulderLeft", "WristLeft"), ("ShoulderRight", "ElbowRight")):
        arm, ref = (j[:, JOINT[b]] - j[:, JOINT[a]] for j in (imported, reference))
        assert np.abs(arm - ref).max() < 0.01
    prepared = tmp_path / "prepared.npz"
    assert main(["data", "prepare", "--raw", str(folder), "--out", str(prepared),
                 "--test-fraction", "1", "--joint-map", str(yaml_file)]) == 0  # fmt: skip
    assert len(load_prepared(prepared).test) > 0


def _broken(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """Broken copies of the real files and what each one's error says."""
    lines = CMU_BVH.read_text().splitlines()
    truncated = tmp_path / "truncated.bvh"
    truncated.write_text("\n".join(lines[:-20]) + "\n")
    no_channels = tmp_path / "no_channels.bvh"
    at = next(i for i, line in enumerate(lines) if "JOINT LeftElbow" in line)
    no_channels.write_text("\n".join(lines[: at + 3] + lines[at + 4 :]) + "\n")
    short_row = tmp_path / "short_row.bvh"
    short_row.write_text("\n".join(lines[:-5] + [lines[-5].rsplit(" ", 1)[0]] + lines[-4:]) + "\n")
    folder = tmp_path / "amc"
    folder.mkdir()
    (folder / "01.asf").write_text((MOCAP / "01.asf").read_text().replace("lthumb", "lthumbx"))
    (folder / "01_11_clip.amc").write_bytes(CMU_AMC.read_bytes())
    return {
        "truncated": (truncated, "truncated: 160 of the 180 frames"),
        "channels": (no_channels, "joint 'LeftElbow' has no CHANNELS"),
        "row": (short_row, "frame 176: 95 values, expected 96"),
        "bone": (folder / "01_11_clip.amc", "bone 'lthumb' is not in the skeleton 01.asf"),
    }


def test_broken_files_are_one_line_errors(tmp_path: Path, capsys) -> None:
    for path, message in _broken(tmp_path).values():
        out = tmp_path / f"{path.stem}.npz"
        assert main(["retarget", str(path), "--robot", "nao", "--method", "analytic",
                     "--out", str(out)]) == 2  # fmt: skip
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and message in err[0], err
        assert not out.exists()


def test_cli_exit_status_and_missing_asf(tmp_path: Path) -> None:
    path, message = _broken(tmp_path)["truncated"]
    out = tmp_path / "x.json"
    res = subprocess.run(
        [sys.executable, "-m", "c3po", "retarget", str(path), "--robot", "nao", "--out", str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert res.returncode == 2 and not out.exists()
    assert len(res.stderr.strip().splitlines()) == 1 and message in res.stderr
    lonely = tmp_path / "alone" / "01_11_clip.amc"
    lonely.parent.mkdir()
    lonely.write_bytes(CMU_AMC.read_bytes())
    with pytest.raises(InputFileError, match="no .asf skeleton beside it: .*--asf"):
        read_recording(lonely)
    rec = read_recording(lonely, asf=MOCAP / "01.asf")
    assert np.allclose(rec.joints, read_recording(CMU_AMC).joints)
    csv = tmp_path / "x.csv"
    csv.write_text(",".join(["0"] * 75) + "\n")
    with pytest.raises(C3POError, match="apply to mocap files"):
        read_recording(csv, units="cm")


def test_position_channels_on_any_joint_and_rotation_order(tmp_path: Path) -> None:
    """A joint with its own position channels takes them as its translation; the rotation
    channels compose in the listed order."""
    bvh = tmp_path / "tiny.bvh"
    bvh.write_text(
        "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
        "Xrotation Zrotation Yrotation\n JOINT B\n {\n  OFFSET 0 1 0\n  CHANNELS 6 Xposition "
        "Yposition Zposition Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 1 0 0\n"
        "  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n"
        "0 0 0 0 0 0 0 2 0 0 0 0\n1 0 0 90 90 0 0 2 0 0 0 0\n"
    )
    m = read_bvh(bvh)
    assert m.names == ["A", "B", "B_end"] and m.fps == 2.0
    assert np.allclose(m.rest, [[0, 0, 0], [0, 1, 0], [1, 1, 0]])
    assert np.allclose(m.positions[0], [[0, 0, 0], [0, 2, 0], [1, 2, 0]])
    # frame 2: root at x=1, R = Rx(90) @ Rz(90) (Rz applied first): B's (0, 2, 0) -> (-2, 0, 0),
    # B_end's (1, 0, 0) -> (0, 1, 0) -> (0, 0, 1)
    assert np.allclose(m.positions[1], [[1, 0, 0], [-1, 0, 0], [-1, 0, 1]])
    with pytest.raises(InputFileError, match="unknown skeleton"):
        to_kinect(m)


def test_mixamo_names_and_a_z_up_skeleton_map_the_same_joints(tmp_path: Path) -> None:
    """The CMU clip with Mixamo-style names (``mixamorig:`` prefix) maps to the same joints, and
    so does its skeleton turned Z-up."""
    import dataclasses

    text = CMU_BVH.read_text()
    names = {"Hips": "Hips", "lowerneck": "Neck", "Neck": "Neck1x", "Head": "Head"}
    for side in ("Left", "Right"):
        names.update({f"{side}Shoulder": f"{side}Arm", f"{side}Elbow": f"{side}ForeArm",
                      f"{side}Wrist": f"{side}Hand", f"{side}Hip": f"{side}UpLeg",
                      f"{side}Knee": f"{side}Leg", f"{side}Ankle": f"{side}Foot"})  # fmt: skip
    lines = []
    for line in text.splitlines():
        fields = line.split()
        if len(fields) == 2 and fields[0] in ("ROOT", "JOINT") and fields[1] in names:
            line = line.replace(fields[1], "mixamorig:" + names[fields[1]])
        lines.append(line)
    mixamo = tmp_path / "mixamo.bvh"
    mixamo.write_text("\n".join(lines) + "\n")
    reference = read_mocap(CMU_BVH)[0]
    mapped, _, info = read_mocap(mixamo)
    assert info["naming"] in ("cmu", "mixamo", "lafan1")
    # the same up to the floor height (the 3ds Max release has toe joints, this copy none)
    shift = mapped[:, JOINT["SpineBase"]] - reference[:, JOINT["SpineBase"]]
    assert np.allclose(shift[:, [0, 2]], 0.0) and np.allclose(shift, shift[0])
    for joint in ("ShoulderLeft", "ElbowLeft", "WristLeft", "WristRight", "KneeLeft", "Head"):
        assert np.allclose(mapped[:, JOINT[joint]] - shift, reference[:, JOINT[joint]])
    motion = read_bvh(CMU_BVH)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y up -> z up
    z_up = dataclasses.replace(
        motion, positions=motion.positions @ turn.T, rest=motion.rest @ turn.T
    )
    joints, info = to_kinect(z_up)
    assert info["up"] == "z"
    assert np.allclose(joints, to_kinect(motion)[0], atol=1e-9)


def test_character_creator_names_map_the_same_joints(tmp_path: Path) -> None:
    """The CMU clip renamed to Reallusion Character Creator's rig (``CC_Base_L_Upperarm``, as
    iClone and ActorCore export it) is recognised without a joint map and maps to the same
    joints."""
    names = {"Hips": "CC_Base_Hip", "Chest": "CC_Base_Spine01", "lowerneck": "CC_Base_NeckTwist01",
             "Neck": "CC_Base_NeckTwist02", "Head": "CC_Base_Head"}  # fmt: skip
    for side, s in (("Left", "L"), ("Right", "R")):
        names.update({f"{side}Shoulder": f"CC_Base_{s}_Upperarm",
                      f"{side}Elbow": f"CC_Base_{s}_Forearm", f"{side}Wrist": f"CC_Base_{s}_Hand",
                      f"{side}Hip": f"CC_Base_{s}_Thigh", f"{side}Knee": f"CC_Base_{s}_Calf",
                      f"{side}Ankle": f"CC_Base_{s}_Foot"})  # fmt: skip
    lines = []
    for line in CMU_BVH.read_text().splitlines():
        fields = line.split()
        if len(fields) == 2 and fields[0] in ("ROOT", "JOINT") and fields[1] in names:
            line = line.replace(fields[1], names[fields[1]])
        lines.append(line)
    cc = tmp_path / "cc.bvh"
    cc.write_text("\n".join(lines) + "\n")
    reference = read_mocap(CMU_BVH)[0]
    mapped, _, info = read_mocap(cc)
    assert info["naming"] == "character-creator"
    shift = mapped[:, JOINT["SpineBase"]] - reference[:, JOINT["SpineBase"]]
    assert np.allclose(shift, shift[0])
    for joint in ("SpineMid", "SpineShoulder", "Neck", "Head", "ShoulderLeft", "ElbowLeft",
                  "WristLeft", "ElbowRight", "WristRight", "KneeLeft", "AnkleRight"):  # fmt: skip
        assert np.allclose(mapped[:, JOINT[joint]] - shift, reference[:, JOINT[joint]])


def test_the_same_cmu_motion_as_bvh_and_as_amc() -> None:
    """CMU 02_05 read from the MotionBuilder BVH release and from the original ASF/AMC: the
    same pelvis, legs and arm directions. The BVH release leaves out two ASF bone lengths (the
    thorax, and the distal forearm bone ``lwrist``): its neck and arms sit one spine bone
    (11.7 cm) lower and its forearms are 9.5 cm shorter, so those are compared from the neck
    base, and the forearm by its direction."""
    bvh = MOCAP / "02_05_start.bvh"
    motion = read_bvh(bvh)
    assert motion.positions.shape[0] == 5  # the release's frame 1 is its reference pose
    import dataclasses

    from_bvh, info = to_kinect(dataclasses.replace(motion, positions=motion.positions[1:]))
    from_amc, _ = to_kinect(read_amc(MOCAP / "02_05_start.amc"))
    assert info["naming"] == "cmu" and len(from_amc) == 4

    def gap(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(a - b, axis=-1).max())

    for joint in ("SpineBase", "SpineMid", "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
                  "HipRight", "KneeRight", "AnkleRight", "FootRight"):  # fmt: skip
        assert gap(from_bvh[:, JOINT[joint]], from_amc[:, JOINT[joint]]) < 0.01, joint
    base = JOINT["SpineShoulder"]
    assert 0.10 < gap(from_bvh[:, base], from_amc[:, base]) < 0.13
    for joint in ("Neck", "Head", "ShoulderLeft", "ElbowLeft", "ShoulderRight", "ElbowRight"):
        k = JOINT[joint]
        assert gap(from_bvh[:, k] - from_bvh[:, base], from_amc[:, k] - from_amc[:, base]) < 0.01
    for side in ("Left", "Right"):
        fb, fa = (
            j[:, JOINT[f"Wrist{side}"]] - j[:, JOINT[f"Elbow{side}"]] for j in (from_bvh, from_amc)
        )
        cos = (fb * fa).sum(-1) / np.linalg.norm(fb, axis=-1) / np.linalg.norm(fa, axis=-1)
        assert (cos > np.cos(np.radians(1.0))).all()


def test_eval_scores_a_mocap_recording(capsys) -> None:
    args = ["eval", "--recording", str(HDM_AMC), "--robot", "nao", "--method", "analytic",
            "--sim", "kinematic", "--no-contacts", "--no-progress", "--json"]  # fmt: skip
    assert main(args) == 0
    import json

    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["commanded"]["reward"]["raw"]["mean"] > 0.5
