"""The prepare pipeline, the prepared-file format and loader, and the default-dataset cache."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from skeleton_fixtures import bodies, motion, write_scene

from c3po.data.align import align
from c3po.data.default import default_dataset
from c3po.data.prepare import prepare, save_npz
from c3po.data.prepared import load_prepared
from c3po.data.skeleton import CLASSES, NTU_ACTION
from c3po.utils.errors import InputFileError

GOOD_PER_CLASS = 6


def _stem(performer: int, cls: str) -> str:
    return f"S001C001P{performer:03d}R001A{NTU_ACTION[cls]:03d}"


@pytest.fixture(scope="module")
def raw(tmp_path_factory):
    """Per class: 6 good scenes plus one each of multi-body, gap, noisy, malformed, excluded."""
    folder = tmp_path_factory.mktemp("raw")
    (folder / "clean").mkdir()
    seed = 0
    for cls in CLASSES:
        for p in range(1, GOOD_PER_CLASS + 6):
            seed += 1
            n = 20 + 3 * p
            clean = motion(n, seed=seed, jitter=0.0)
            noisy = motion(n, seed=seed, jitter=0.003)
            frames = [[]] + bodies(noisy) + [[]]  # leading/trailing empty frames are dropped
            np.save(
                folder / "clean" / f"{_stem(p, cls)}.npy",
                np.concatenate([clean[:1], clean, clean[:1]]),
            )
            kind = p - GOOD_PER_CLASS
            if kind == 1:  # a second body
                frames[5] = frames[5] + bodies(motion(1, seed=99), body_id=5)[0]
            elif kind == 2:  # an empty frame inside
                frames[8] = []
            elif kind == 3:  # severe jitter
                frames = bodies(motion(n, seed=seed, jitter=0.05))
            path = write_scene(folder, _stem(p, cls), frames)
            if kind == 4:  # malformed: a joint count of 24
                lines = path.read_text().splitlines()
                lines[4] = "24"  # line 5: after the empty first frame and the body line
                path.write_text("\n".join(lines))
    write_scene(folder, "S001C001P001R001A001", bodies(motion(30)))  # drinking water: not ours
    write_scene(folder, "clip_01", bodies(motion(30)))  # not an NTU name
    (folder / "exclude.txt").write_text(
        "".join(f"/elsewhere/{_stem(GOOD_PER_CLASS + 5, c)}.skeleton\n" for c in CLASSES)
    )
    return folder


def test_report_counts_each_reason(raw, tmp_path):
    report = prepare(raw, tmp_path / "d.npz", exclude=[raw / "exclude.txt"], seed=0)
    out = report.to_json()
    assert set(out) >= {"classes", "rejected"}
    assert list(out["classes"]) == list(CLASSES)
    for cls in CLASSES:
        row = out["classes"][cls]
        assert set(row) == {"total", "kept", "train", "test", "train_frames", "test_frames"}
        assert row["total"] == GOOD_PER_CLASS + 5
        assert row["kept"] == GOOD_PER_CLASS
        assert (row["train"], row["test"]) == (5, 1)
        assert row["train_frames"] + row["test_frames"] == sum(20 + 3 * p for p in range(1, 7))
    rejected = out["rejected"]
    assert {k: v for k, v in rejected.items() if v} == {
        "multi_body": 6, "gap": 6, "noisy": 6, "malformed": 6, "excluded": 6, "other_action": 1,
        "bad_name": 1,
    }  # fmt: skip
    assert len(report.rejections) == 32
    reasons = {stem: reason for stem, reason, _ in report.rejections}
    assert reasons[_stem(GOOD_PER_CLASS + 1, "salute")] == "multi_body"
    assert "Cheer up" in report.table() and "56" not in report.table().split("\n")[0]
    listed = (tmp_path / "d.rejected.txt").read_text().splitlines()
    assert len(listed) == 32 and all("  # " in line for line in listed)


def test_prepared_file_contents(raw, tmp_path):
    prepare(raw, tmp_path / "d.npz", seed=0)
    data = load_prepared(tmp_path / "d.npz")
    assert data.classes == CLASSES
    assert data.has_clean
    n_train, n_test = len(data.train), len(data.test)
    assert n_train > 5 * n_test > 0
    assert data.train.x.dtype == np.float32 and data.train.x.shape == (n_train, 25, 3)
    assert data.train.scene.dtype == np.int32 and data.train.frame.dtype == np.int32
    assert data.train.cls.dtype == np.int64
    assert set(data.train.scene.tolist()).isdisjoint(data.test.scene.tolist())
    stems = data.scenes.tolist()
    assert stems == sorted(stems) and len(stems) == 7 * len(CLASSES)  # the excluded ones are kept
    # every row is the aligned source frame of its scene; clean rows align the clean skeleton
    for split in (data.train, data.test):
        for scene in np.unique(split.scene)[:3]:
            rows = np.flatnonzero(split.scene == scene)
            stem = stems[scene]
            p = int(stem[9:12])
            assert split.cls[rows[0]] == CLASSES.index(
                next(c for c in CLASSES if NTU_ACTION[c] == int(stem[-3:]))
            )
            np.testing.assert_array_equal(split.frame[rows], np.arange(1, 21 + 3 * p))
            seed = 1 + CLASSES.index(CLASSES[split.cls[rows[0]]]) * (GOOD_PER_CLASS + 5) + p - 1
            src = motion(20 + 3 * p, seed=seed, jitter=0.003)
            np.testing.assert_allclose(split.x[rows], align(src), atol=1e-6)
            clean = motion(20 + 3 * p, seed=seed, jitter=0.0)
            np.testing.assert_allclose(split.clean[rows], align(clean), atol=1e-6)
    meta = data.meta
    assert meta["seed"] == 0 and meta["version"] and meta["source"]["files"] == 68
    assert meta["table"]["classes"]["cheer_up"]["total"] == GOOD_PER_CLASS + 5
    split_lists = (tmp_path / "d.test.txt").read_text().split()
    assert sorted(split_lists) == sorted(stems[i] for i in np.unique(data.test.scene))


def test_same_seed_gives_byte_identical_outputs(raw, tmp_path):
    prepare(raw, tmp_path / "a.npz", seed=3)
    prepare(raw, tmp_path / "b.npz", seed=3)
    prepare(raw, tmp_path / "c.npz", seed=4)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    assert (tmp_path / "a.train.txt").read_text() == (tmp_path / "b.train.txt").read_text()
    assert (tmp_path / "a.test.txt").read_text() != (tmp_path / "c.test.txt").read_text()


def test_strict_stops_at_the_first_malformed_file(raw, tmp_path):
    with pytest.raises(InputFileError, match=r"P010R001A022\.skeleton:5: joint count is 24"):
        prepare(raw, tmp_path / "d.npz", strict=True)
    assert not (tmp_path / "d.npz").exists()


def test_class_interleaved_order(raw, tmp_path):
    prepare(raw, tmp_path / "d.npz", seed=0, test_fraction=0.5)
    test = load_prepared(tmp_path / "d.npz").test
    rows = test.class_interleaved()
    assert sorted(rows.tolist()) == list(range(len(test)))
    scenes = [int(s) for s in test.scene[rows]]
    order = list(dict.fromkeys(scenes))  # scenes in order of first appearance
    classes = [int(test.cls[rows][scenes.index(s)]) for s in order]
    assert classes[:12] == list(range(6)) * 2  # one scene of each class in turn
    for s in order:  # each scene contiguous and in temporal order
        idx = [k for k, v in enumerate(scenes) if v == s]
        assert idx == list(range(idx[0], idx[0] + len(idx)))
        assert np.all(np.diff(test.frame[rows][idx]) == 1)
    assert len(test.class_interleaved(max_frames=50)) == 50
    np.testing.assert_array_equal(test.class_interleaved(50), rows[:50])


def test_loader_names_missing_key_and_bad_files(raw, tmp_path):
    prepare(raw, tmp_path / "d.npz")
    with np.load(tmp_path / "d.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    del arrays["test_frame"]
    save_npz(tmp_path / "partial.npz", arrays)
    with pytest.raises(InputFileError, match="missing key 'test_frame'"):
        load_prepared(tmp_path / "partial.npz")
    whole = (tmp_path / "d.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(whole[: len(whole) // 2])
    with pytest.raises(InputFileError, match="cut.npz"):
        load_prepared(tmp_path / "cut.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(InputFileError, match="text.npz"):
        load_prepared(tmp_path / "text.npz")
    with pytest.raises(InputFileError, match="not found"):
        load_prepared(tmp_path / "none.npz")
    np.save(tmp_path / "array.npy", np.zeros((3, 25, 3)))  # an array, not a prepared dataset
    with pytest.raises(InputFileError, match=r"array.npy: not a prepared dataset"):
        load_prepared(tmp_path / "array.npy")


def test_save_npz_is_deterministic_and_loadable(tmp_path):
    arrays = {"a": np.arange(5), "s": np.array(["x", "yz"]), "m": np.array(json.dumps({"k": 1}))}
    save_npz(tmp_path / "1.npz", arrays)
    save_npz(tmp_path / "2.npz", arrays)
    assert (tmp_path / "1.npz").read_bytes() == (tmp_path / "2.npz").read_bytes()
    with zipfile.ZipFile(tmp_path / "1.npz") as zf:
        assert {i.date_time for i in zf.infolist()} == {(1980, 1, 1, 0, 0, 0)}
    with np.load(tmp_path / "1.npz") as npz:
        np.testing.assert_array_equal(npz["a"], np.arange(5))
        assert json.loads(str(npz["m"])) == {"k": 1}


def test_default_dataset_is_built_once_and_atomically(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("C3PO_CACHE", str(tmp_path / "cache"))
    path = default_dataset(scenes_per_class=2)
    assert path.is_file() and path.parent.parent == tmp_path / "cache"
    # generating says so in one line on stderr (it takes a while); a cached use is silent
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "generating the default synthetic dataset" in err[0]
    assert str(path.parent) in err[0]
    data = load_prepared(path)
    assert data.has_clean and len(data.train) > 0
    stamp = path.stat().st_mtime_ns
    assert default_dataset(scenes_per_class=2) == path and path.stat().st_mtime_ns == stamp
    assert capsys.readouterr().err == ""
    leftovers = [p.name for p in (tmp_path / "cache").iterdir() if p.name.startswith(".")]
    assert leftovers == [] and not (path.parent / "raw").exists()
    assert (
        default_dataset(tmp_path / "other", scenes_per_class=2).parent.parent == tmp_path / "other"
    )


def test_default_dataset_cache_follows_the_pipeline_source(tmp_path, monkeypatch):
    """A changed generator or refinement must not reuse a dataset built by the old code."""
    from c3po.data import default as dataset

    monkeypatch.setenv("C3PO_CACHE", str(tmp_path / "cache"))
    fingerprint = dataset.pipeline_fingerprint()
    assert len(fingerprint) == 12 and fingerprint == dataset.pipeline_fingerprint()
    first = default_dataset(scenes_per_class=2)
    assert fingerprint in first.parent.name
    monkeypatch.setattr(dataset, "pipeline_fingerprint", lambda: "0" * 12)
    second = default_dataset(scenes_per_class=2)
    assert second != first and second.is_file() and first.is_file()


def test_prepare_writes_no_dataset_with_an_empty_split(raw, tmp_path):
    from c3po.utils.errors import C3POError

    one = tmp_path / "one"
    one.mkdir()
    (one / "S001C001P001R001A022.skeleton").write_bytes(
        (raw / "S001C001P001R001A022.skeleton").read_bytes()
    )
    out = tmp_path / "d.npz"
    with pytest.raises(C3POError, match=r"d.npz: not written: the test split is empty \(1 scene"):
        prepare(one, out)
    assert not out.exists() and (tmp_path / "d.rejected.txt").is_file()
    assert not (tmp_path / "d.train.txt").exists() and not (tmp_path / "d.test.txt").exists()
    with pytest.raises(C3POError, match=r"--out: .*x.txt: expected a .npz file name"):
        prepare(raw, tmp_path / "x.txt")
    assert not (tmp_path / "x.txt").exists()
