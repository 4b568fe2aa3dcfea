"""Real motion in: labels, mocap sets (``c3po data import``), the virtual Kinect
(``c3po data kinect``), ``c3po data prepare`` on any folder, and the shipped HDM05 / CMU sets."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from c3po.cli import main
from c3po.data.labels import Label, Labeller, read_labels
from c3po.data.merge import merge_prepared
from c3po.data.mocap_set import (
    import_mocap,
    is_mocap_set,
    load_mocap_set,
    read_clips,
    resolve_set,
    shipped_sets,
)
from c3po.data.prepare import prepare, split_subjects
from c3po.data.prepared import load_prepared
from c3po.data.skeleton import JOINT
from c3po.data.virtual_kinect import capture_clip, write_kinect_folder
from c3po.utils.errors import C3POError, InputFileError

MOCAP = Path(__file__).parent / "data" / "mocap"


def _bone(j: np.ndarray, a: str, b: str) -> np.ndarray:
    return np.linalg.norm(j[:, JOINT[a]] - j[:, JOINT[b]], axis=-1)


# ------------------------------------------------------------------------------------------
# labels


def test_labels_from_names_folders_and_sidecar(tmp_path):
    root = tmp_path / "raw"
    (root / "salsa").mkdir(parents=True)
    for name in ("HDM_bd_squat1Reps_003_120.amc", "S001C002P003R001A023.skeleton",
                 "salsa/60_01.bvh", "loose.npy"):  # fmt: skip
        (root / name).write_text("")
    label = Labeller(root)
    assert label(root / "HDM_bd_squat1Reps_003_120.amc") == Label("squat1Reps", "bd", "hdm05")
    assert label(root / "S001C002P003R001A023.skeleton") == Label("hand_waving", "P003", "ntu")
    assert label(root / "salsa/60_01.bvh") == Label("salsa", "60", "cmu")
    assert label(root / "loose.npy").cls == "unlabelled"
    assert Labeller(root, r"^(\d+)_").__call__(root / "salsa/60_01.bvh").subject == "60"
    # a sidecar wins over every name, and must list every recording
    (root / "labels.csv").write_text("file,class,subject\nloose,wave,anna\nsalsa/60_01.bvh,x,y\n")
    label = Labeller(root)
    assert label(root / "loose.npy") == Label("wave", "anna", "")
    assert label(root / "salsa/60_01.bvh") == Label("x", "y", "")
    with pytest.raises(InputFileError, match="no line for HDM_bd_squat1Reps_003_120"):
        label(root / "HDM_bd_squat1Reps_003_120.amc")


@pytest.mark.parametrize(
    "text, message",
    [("name,class\na,b\n", "line 1: no 'file' column"),
     ("file,class,colour\na,b,c\n", "unknown column 'colour'"),
     ("file,class\na,b\na,c\n", "line 3: a is listed twice"),
     ("file,class\n,b\n", "line 2: no file named")],
)  # fmt: skip
def test_bad_labels_file_names_the_line(tmp_path, text, message):
    path = tmp_path / "labels.csv"
    path.write_text(text)
    with pytest.raises(InputFileError, match=message) as err:
        read_labels(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_split_by_subject_holds_out_whole_subjects():
    stems = [f"{s}_{k}" for s in "abcde" for k in range(4)]
    subjects = [s[0] for s in stems]
    split = split_subjects(stems, subjects, seed=3, test_fraction=0.3)
    held = {s[0] for s in split.test}
    assert not held & {s[0] for s in split.train}
    assert len(split.test) >= 0.3 * len(stems) and 1 <= len(held) <= 4
    assert split == split_subjects(stems, subjects, seed=3, test_fraction=0.3)  # seeded
    named = split_subjects(stems, subjects, test_subjects=["e"])
    assert {s[0] for s in named.test} == {"e"} and len(named.train) == 16
    with pytest.raises(C3POError, match="no scene of subject 'z'"):
        split_subjects(stems, subjects, test_subjects=["z"])


# ------------------------------------------------------------------------------------------
# mocap sets


def test_import_reads_every_mocap_file_into_one_set(tmp_path):
    out = tmp_path / "set.npz"
    assert main(["data", "import", str(MOCAP), "--out", str(out), "--licence", "mixed"]) == 0
    assert is_mocap_set(out) and not is_mocap_set(MOCAP / "01.asf")
    data = load_mocap_set(out)
    names = {c.name: c for c in data}
    # two files share the name 02_05_start: those two are named with their suffix
    assert set(names) == {"131_01_start", "cmu_daz_salsa_12_clip", "01_11_clip",
                          "02_05_start.bvh", "02_05_start.amc",
                          "HDM_bk_hopBothLegs1hops_020_120"}  # fmt: skip
    hop = names["HDM_bk_hopBothLegs1hops_020_120"]
    assert (hop.cls, hop.subject) == ("hopBothLegs1hops", "bk")
    assert names["131_01_start"].subject == "131" and data.meta["licence"] == "mixed"
    # millimetres: what is read back is the recording within half a millimetre
    from c3po.data.recording import read_recording

    direct = read_recording(MOCAP / "HDM_bk_hopBothLegs1hops_020_120.amc").joints
    assert np.abs(hop.joints - direct).max() <= 0.0005 + 1e-9
    assert len(hop.joints) == len(direct)
    # equal input, byte-identical set
    again = tmp_path / "again.npz"
    import_mocap(MOCAP, again, licence="mixed")
    assert again.read_bytes() == out.read_bytes()


def test_import_keeps_classes_and_cuts_clips(tmp_path):
    out = tmp_path / "hop.npz"
    s = import_mocap(MOCAP, out, classes=["hopBothLegs1hops"], max_seconds=0.3)
    assert [c.name for c in s] == ["HDM_bk_hopBothLegs1hops_020_120"]
    assert len(s.clips[0].joints) == 9  # of 14
    # the same clips read without a set (the virtual Kinect's folder input): nothing is written
    written = sorted(tmp_path.iterdir())
    clips = read_clips(MOCAP, classes=["hopBothLegs1hops"], max_seconds=0.3)
    assert [(c.name, c.cls, c.subject) for c in clips] == [(c.name, c.cls, c.subject) for c in s]
    assert np.array_equal(clips[0].joints, s.clips[0].joints)
    assert sorted(tmp_path.iterdir()) == written
    with pytest.raises(C3POError, match="--classes: no recording of dance"):
        import_mocap(MOCAP, tmp_path / "x.npz", classes=["dance"])
    assert not (tmp_path / "x.npz").exists()


def test_a_damaged_set_is_one_line_naming_the_file(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 not really")
    assert main(["data", "prepare", "--raw", str(bad), "--out", str(tmp_path / "o.npz")]) == 2
    good = tmp_path / "set.npz"
    import_mocap(MOCAP, good, classes=["hopBothLegs1hops"])
    arrays = dict(np.load(good))
    arrays["clip_start"] = arrays["clip_start"][:-1]
    np.savez(tmp_path / "cut.npz", **arrays)
    with pytest.raises(InputFileError, match="disagree in length") as err:
        load_mocap_set(tmp_path / "cut.npz")
    assert "cut.npz" in str(err.value)


# ------------------------------------------------------------------------------------------
# the shipped sets


def test_shipped_sets_hold_real_human_bodies():
    assert shipped_sets() == ["cmu_dance", "cmu_subjects", "hdm05"]
    hdm = load_mocap_set(resolve_set("hdm05"))
    assert len(hdm) == 288 and len({c.subject for c in hdm}) == 5
    assert len({c.cls for c in hdm}) == 11 and "CC BY-SA" in hdm.meta["licence"]
    cmu = load_mocap_set(resolve_set("cmu_dance"))
    assert {c.cls for c in cmu} == {"salsa", "martial", "indian"} and len(cmu) == 43
    people = load_mocap_set(resolve_set("cmu_subjects"))
    assert len(people) == 61 and {c.subject for c in people} == {"01", "02", "03", "05", "06", "07"}
    assert {"dance", "basketball", "swordplay", "walk"} <= {c.cls for c in people}
    assert "mocap.cs.cmu.edu" in people.meta["attribution"]
    for data in (hdm, cmu, people):
        j = np.concatenate([c.joints for c in data])
        for a, b, lo, hi in (("ShoulderLeft", "ShoulderRight", 0.20, 0.50),
                             ("ShoulderLeft", "ElbowLeft", 0.20, 0.40),
                             ("ElbowRight", "WristRight", 0.18, 0.35)):  # fmt: skip
            median = float(np.median(_bone(j, a, b)))
            assert lo < median < hi, (a, b, median)
        # upright and facing the camera: head above the pelvis, the left shoulder on -x
        head = np.median(j[:, JOINT["Head"], 1] - j[:, JOINT["SpineBase"], 1])
        side = np.median(j[:, JOINT["ShoulderLeft"], 0] - j[:, JOINT["ShoulderRight"], 0])
        assert head > 0.3 and side < -0.1


# ------------------------------------------------------------------------------------------
# the virtual Kinect


def test_virtual_kinect_films_a_clip_with_sensor_noise_and_keeps_the_truth():
    clip = load_mocap_set(resolve_set("hdm05")).clips[0]
    takes = capture_clip(clip.joints, "clip", seed=0)
    assert [t.camera for t in takes] == [1, 2, 3]
    bones = [("ShoulderLeft", "ElbowLeft"), ("ElbowRight", "WristRight"), ("SpineBase", "SpineMid")]
    for take in takes:
        # the truth is the clip moved rigidly in front of the camera: bones keep their lengths
        for a, b in bones:
            np.testing.assert_allclose(_bone(take.clean, a, b), _bone(clip.joints, a, b), atol=1e-9)
        assert 1.5 < np.median(take.clean[:, JOINT["SpineMid"], 2]) < 4.0  # in view, metres away
        noisy = np.stack([frame[0].joints[:, :3] for frame in take.skeleton.frames])
        err = np.linalg.norm(noisy - take.clean, axis=-1)
        assert 0.005 < np.median(err) < 0.05  # Kinect-like: centimetres, not metres
        states = np.stack([frame[0].joints[:, 11] for frame in take.skeleton.frames])
        assert set(np.unique(states)) <= {1.0, 2.0} and (states == 2.0).mean() > 0.5
    assert len({round(t.view_deg) for t in takes}) == 3  # three views
    again = capture_clip(clip.joints, "clip", seed=0)
    np.testing.assert_array_equal(
        again[1].skeleton.frames[5][0].joints, takes[1].skeleton.frames[5][0].joints
    )
    other = capture_clip(clip.joints, "clip", seed=1)
    assert not np.allclose(other[1].clean, takes[1].clean)
    with pytest.raises(C3POError, match="no camera 4"):
        capture_clip(clip.joints, "clip", 0, cameras=[4])


def test_kinect_folder_prepares_with_labels_clean_truth_and_subject_split(tmp_path):
    src = tmp_path / "hdm.npz"
    import_mocap(MOCAP, src, classes=["hopBothLegs1hops"])
    raw = tmp_path / "raw"
    summary = write_kinect_folder(src, raw, seed=0, cameras=[1, 3])
    assert summary["files"] == 2 and (raw / "labels.csv").is_file()
    assert sorted(p.name for p in (raw / "clean").iterdir()) == [
        "HDM_bk_hopBothLegs1hops_020_120_C001.npy", "HDM_bk_hopBothLegs1hops_020_120_C003.npy"]  # fmt: skip
    out = tmp_path / "kinect.npz"
    report = prepare(raw, out, test_fraction=1.0, noise_threshold=12, min_frames=10)  # 14 frames
    data = load_prepared(out)
    assert data.has_clean and data.classes == ("hopBothLegs1hops",) and len(data.train) == 0
    assert report.classes["hopBothLegs1hops"].test == 2
    gap = np.linalg.norm(data.test.x - data.test.clean, axis=-1)
    assert 0.005 < np.median(gap) < 0.05  # the sensor's noise, against the clean truth
    assert data.meta["subjects"] == dict.fromkeys(data.scenes.tolist(), "bk")


# ------------------------------------------------------------------------------------------
# prepare on any folder


def test_prepare_any_folder_of_recordings_by_class_and_subject(tmp_path, capsys):
    raw = tmp_path / "raw"
    (raw / "salsa").mkdir(parents=True)
    for name in ("01.asf", "01_11_clip.amc", "02.asf", "HDM_bk.asf",
                 "HDM_bk_hopBothLegs1hops_020_120.amc", "131_01_start.bvh"):  # fmt: skip
        shutil.copy(MOCAP / name, raw / name)
    shutil.copy(MOCAP / "cmu_daz_salsa_12_clip.bvh", raw / "salsa" / "12_01.bvh")
    out = tmp_path / "real.npz"
    status = main(["data", "prepare", "--raw", str(raw), "--out", str(out),
                   "--test-subjects", "bk", "--min-frames", "10", "--json"])  # fmt: skip
    assert status == 0
    text = capsys.readouterr().out
    assert "hopBothLegs1hops" in text and "salsa" in text and "unlabelled" in text
    report = json.loads(text.strip().splitlines()[-1])
    assert report["classes"]["hopBothLegs1hops"] == {
        "total": 1, "kept": 1, "train": 0, "test": 1, "train_frames": 0,
        "test_frames": report["test_frames"]}  # fmt: skip
    data = load_prepared(out)
    assert data.has_clean  # motion capture is its own clean truth
    np.testing.assert_array_equal(data.train.x, data.train.clean)
    assert sorted(data.scenes.tolist()) == sorted(
        ["01_11_clip", "HDM_bk_hopBothLegs1hops_020_120", "131_01_start", "12_01"]
    )
    assert data.meta["split"] == {"by": "subject", "test_subjects": ["bk"]}
    # only some classes, and an evaluation-only file
    assert main(["data", "prepare", "--raw", str(raw), "--out", str(tmp_path / "s.npz"),
                 "--classes", "salsa", "--test-fraction", "1", "--min-frames", "10"]) == 0  # fmt: skip
    only = load_prepared(tmp_path / "s.npz")
    assert only.classes == ("salsa",) and len(only.train) == 0 and len(only.test) == 90 // 2


@pytest.mark.parametrize(
    "extra, message",
    [(["--test-subjects", "nobody"], "no scene of subject 'nobody'"),
     (["--classes", "dance"], "no scene was kept"),
     (["--test-fraction", "0"], "--test-fraction: must be in (0, 1]"),
     (["--subject-regex", "(("], "--subject-regex: not a regular expression")],
)  # fmt: skip
def test_prepare_bad_options_are_one_line_and_write_nothing(tmp_path, capsys, extra, message):
    out = tmp_path / "x.npz"
    assert main(["data", "prepare", "--raw", "hdm05", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not out.exists()


# ------------------------------------------------------------------------------------------
# reading by --format, scoring per category and recording


def test_format_reads_a_recording_whatever_its_suffix(tmp_path, capsys):
    txt = tmp_path / "walk.txt"
    shutil.copy(MOCAP / "131_01_start.bvh", txt)
    png = tmp_path / "walk.png"
    assert main(["data", "show", str(txt), "--out", str(png)]) == 2
    err = capsys.readouterr().err
    assert "unknown recording type '.txt'" in err and "--format" in err and not png.exists()
    assert main(["data", "show", str(txt), "--format", "bvh", "--out", str(png)]) == 0
    assert png.stat().st_size > 1000
    assert main(["data", "show", str(txt), "--format", "amc", "--out", str(png)]) == 2


def test_eval_reports_each_category_and_recording(tmp_path, capsys):
    data = tmp_path / "real.npz"
    prepare("hdm05", data, classes="squat1Reps,kickLFront1Reps", test_subjects=["tr"])
    status = main(["eval", "--robot", "nao", "--method", "analytic", "--data", str(data),
                   "--frames", "400", "--no-contacts", "--no-progress", "--per-recording",
                   "--json"])  # fmt: skip
    assert status == 0
    out = capsys.readouterr().out
    result = json.loads(out.strip().splitlines()[-1])
    b = result["breakdown"]
    assert b["against"] == "clean" and set(b["per_class"]) == {"squat1Reps", "kickLFront1Reps"}
    assert sum(r["frames"] for r in b["per_class"].values()) == result["frames"] == 400
    assert sum(r["frames"] for r in b["per_scene"].values()) == 400
    assert all(name.startswith("HDM_tr_") for name in b["per_scene"])  # the held-out actor
    # the per-category figures are the mean's parts, frame-weighted
    mean = sum(r["frames"] * r["reached"] for r in b["per_class"].values()) / 400
    assert mean == pytest.approx(result["reward"]["clean"]["mean"], abs=1e-5)
    assert "squat1Reps" in out and "HDM_tr_" in out  # the category and recording tables


def test_a_mocap_recording_is_scored_against_itself_as_the_clean_motion(capsys):
    status = main(["eval", "--robot", "nao", "--method", "analytic", "--recording",
                   str(MOCAP / "01_11_clip.amc"), "--no-contacts", "--no-progress", "--json"])  # fmt: skip
    assert status == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["reward"]["clean"] == result["reward"]["raw"]
    assert result["breakdown"] is None  # one recording: the mean is all there is


def test_merge_trains_on_several_sources_and_keeps_each_split(tmp_path, capsys):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    prepare("hdm05", a, classes="squat1Reps", test_subjects=["tr"])
    prepare("hdm05", b, classes="squat1Reps,grabHighR", test_subjects=["bd"])
    out = tmp_path / "mix.npz"
    assert main(["data", "merge", str(a), str(b), "--out", str(out), "--repeat", "2,1"]) == 0
    mix, da, db = load_prepared(out), load_prepared(a), load_prepared(b)
    assert mix.classes == ("squat1Reps", "grabHighR") and mix.has_clean
    assert len(mix.train) == 2 * len(da.train) + len(db.train)
    assert len(mix.test) == len(da.test) + len(db.test)
    # both inputs hold the same squat clips: their stems are told apart by the input's name
    assert len(set(mix.scenes.tolist())) == len(mix.scenes) == len(da.scenes) + len(db.scenes)
    assert sum(s.startswith("a:") for s in mix.scenes.tolist()) == len(da.scenes)
    # rows keep their frames, classes and scenes
    rows = slice(2 * len(da.train), None)
    np.testing.assert_array_equal(mix.train.x[rows], db.train.x)
    assert [mix.classes[c] for c in mix.train.cls[rows]] == [db.classes[c] for c in db.train.cls]
    names = [mix.scenes[i] for i in mix.test.scene[: len(da.test)]]
    assert names == [f"a:{da.scenes[i]}" for i in da.test.scene]
    assert main(["data", "merge", str(a), "--out", str(out)]) == 2
    assert main(["data", "merge", str(a), str(b), "--out", str(out), "--repeat", "0,1"]) == 2
    assert "--repeat" in capsys.readouterr().err


def test_merge_takes_an_input_with_an_empty_split(tmp_path):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    prepare("hdm05", a, classes="squat1Reps", test_fraction=1.0)  # no training frame
    prepare("hdm05", b, classes="grabHighR", test_subjects=["bd"])
    out = tmp_path / "mix.npz"
    summary = merge_prepared([a, b], out)
    mix, da, db = load_prepared(out), load_prepared(a), load_prepared(b)
    assert len(da.train) == 0 and summary["inputs"][0]["train_frames"] == 0
    assert mix.classes == ("squat1Reps", "grabHighR") and mix.train.cls.dtype == np.int64
    assert [mix.classes[c] for c in mix.train.cls] == [db.classes[c] for c in db.train.cls]
    assert [mix.classes[c] for c in mix.test.cls] == (
        [da.classes[c] for c in da.test.cls] + [db.classes[c] for c in db.test.cls])  # fmt: skip


def test_the_training_mix_holds_hdm05_without_its_held_out_actor_and_categories():
    """The default recipes' data: the synthetic set, HDM05's training classes through the
    virtual Kinect (three cameras) and clean, the clean clips repeated; the held-out actor only
    in the test split, the held-out categories nowhere."""
    from c3po.data.default import (
        HDM05_HELD_OUT_CLASSES,
        HDM05_TEST_ACTOR,
        MIX,
        MIX_REPEAT,
        dataset_path,
        default_dataset,
    )
    from c3po.data.prepare import sidecar_path
    from c3po.data.prepared import load_prepared

    path = dataset_path(MIX)
    mix, synthetic = load_prepared(path), load_prepared(default_dataset())
    assert set(synthetic.classes) <= set(mix.classes)
    assert not set(HDM05_HELD_OUT_CLASSES) & set(mix.classes)
    train = sidecar_path(path, "train.txt").read_text().split()
    test = sidecar_path(path, "test.txt").read_text().split()
    actor = f"HDM_{HDM05_TEST_ACTOR}_"
    hdm_train = [s for s in train if s.startswith("HDM_")]
    assert hdm_train and not any(s.startswith(actor) for s in train)
    assert sum(s.startswith(actor) for s in test) > 0
    kinect = [s for s in hdm_train if s.rsplit("_", 1)[-1].startswith("C00")]
    assert len(kinect) == 3 * (len(hdm_train) - len(kinect))  # three cameras per clean clip
    clean = load_prepared(path.parent / "hdm05_clean.npz").train
    kin = load_prepared(path.parent / "hdm05_kinect.npz").train
    assert len(mix.train) == len(synthetic.train) + MIX_REPEAT[1] * len(kin) + MIX_REPEAT[2] * len(
        clean
    )
