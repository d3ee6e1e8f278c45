"""The content-keyed array cache under the user's cache folder: mesh files and mesh-hull features are
read back bit for bit, a damaged or inconsistent entry is rebuilt (never an error), and
EEGRASP_NO_CACHE or an unwritable folder only cost the time."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import pytest

from eegrasp import arraycache
from eegrasp.planner import touch


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("EEGRASP_NO_CACHE", raising=False)
    return tmp_path / "eegrasp"


def _icosahedron(r: float = 0.01) -> np.ndarray:
    """The 12 vertices of an icosahedron of circumradius r, slightly stretched (no symmetry shortcuts)."""
    p = (1 + 5**0.5) / 2
    v = np.array([[s1, s2 * p, 0] for s1 in (-1, 1) for s2 in (-1, 1)], float)
    v = np.vstack([v, v[:, [2, 0, 1]], v[:, [1, 2, 0]]])
    return r * v / np.linalg.norm(v[0]) * np.array([1.0, 1.3, 0.8])


def _same_parts(a: list, b: list) -> None:
    assert len(a) == len(b)
    for (pa, fa, sa, ca, ha), (pb, fb, sb, cb, hb) in zip(a, b, strict=True):
        assert np.array_equal(pa, pb) and np.array_equal(ca, cb) and np.array_equal(ha, hb) and sa == sb == []
        assert len(fa) == len(fb)
        for x, y in zip(fa, fb, strict=True):
            assert len(x) == len(y) == 7
            assert all(np.array_equal(np.asarray(u), np.asarray(w)) for u, w in zip(x, y, strict=True))
            assert type(x[4]) is type(y[4]) is bool and type(x[5]) is type(y[5]) is float


@pytest.mark.parametrize("scale", [0.4, 6.0])  # one piece; several MESH_CELL pieces, many facets
def test_mesh_features_are_read_back_bit_for_bit(cache, monkeypatch, scale):
    v = _icosahedron(0.01 * scale)
    fresh = touch._mesh_parts(v)
    assert sum(len(f) for _, f, *_ in fresh) > 0 and (len(fresh) > 1) == (scale > 1.0)
    first = touch.cached_mesh_parts(v)  # miss: built and stored
    _same_parts(first, fresh)
    entries = list((cache / "mesh-features").glob("*.npz"))
    assert len(entries) == 1

    def no_build(_v):
        raise AssertionError("a hit must not rebuild")

    monkeypatch.setattr(touch, "_mesh_parts", no_build)
    _same_parts(touch.cached_mesh_parts(v), fresh)  # hit
    monkeypatch.setattr(touch, "_mesh_parts", lambda _v: fresh)
    other = touch.cached_mesh_parts(v * 1.01)  # other vertices: another entry
    assert other is not None and len(list((cache / "mesh-features").glob("*.npz"))) == 2


@pytest.mark.parametrize("damage", ["garbage", "truncated", "wrong fields", "inconsistent counts", "pickled"])
def test_a_damaged_mesh_feature_entry_is_rebuilt(cache, damage):
    v = _icosahedron()
    fresh = touch.cached_mesh_parts(v)
    (entry,) = (cache / "mesh-features").glob("*.npz")
    good = entry.read_bytes()
    if damage == "garbage":
        entry.write_bytes(b"not a zip")
    elif damage == "truncated":
        entry.write_bytes(good[: len(good) // 2])
    else:
        with np.load(entry) as z:
            arrays = {k: z[k] for k in z.files}
        if damage == "wrong fields":
            arrays.pop("edges")
        elif damage == "inconsistent counts":
            arrays["point_count"] = arrays["point_count"] + 1
        else:
            arrays["points"] = np.array([object()], dtype=object)
        with open(entry, "wb") as fh:
            np.savez(fh, **arrays)
    _same_parts(touch.cached_mesh_parts(v), fresh)
    assert entry.read_bytes() == good  # rewritten


def test_no_cache_and_an_unwritable_folder_only_cost_the_time(cache, monkeypatch, tmp_path):
    v = _icosahedron()
    monkeypatch.setenv("EEGRASP_NO_CACHE", "1")
    _same_parts(touch.cached_mesh_parts(v), touch._mesh_parts(v))
    assert not cache.exists()
    monkeypatch.delenv("EEGRASP_NO_CACHE")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # the cache folder cannot be created under a file
    _same_parts(touch.cached_mesh_parts(v), touch._mesh_parts(v))


def test_content_key_separates_kinds_and_byte_boundaries():
    k = arraycache.content_key
    assert k("a", b"xy", b"z") != k("a", b"x", b"yz")
    assert k("a", b"x") != k("b", b"x")
    assert k("a", b"x") == k("a", b"x")


def test_dae_meshes_are_read_back_from_the_cache(cache, rosee, monkeypatch):
    """A COLLADA mesh (the Schunk SVH's): the second load does not parse the file, and gives the same
    arrays; a corrupt entry is re-parsed."""
    from eegrasp.hand import geometry

    dae = rosee / "configs" / "meshes" / "d10.dae"
    v0, f0 = geometry._trimesh_arrays(dae, dae, "mesh")
    v1, f1 = geometry._cached_trimesh_arrays(dae, dae, "mesh")
    assert np.array_equal(v0, v1) and np.array_equal(f0, f1)

    def no_parse(*_a):
        raise AssertionError("a hit must not parse the file")

    monkeypatch.setattr(geometry, "_trimesh_arrays", no_parse)
    v2, f2 = geometry._cached_trimesh_arrays(dae, dae, "mesh")
    assert np.array_equal(v0, v2) and np.array_equal(f0, f2) and f2.dtype == np.int64
    (entry,) = (cache / "mesh-files").glob("*.npz")
    with open(entry, "wb") as fh:
        np.savez(fh, vertices=v0, faces=f0 + len(v0))  # indices out of range: fails validate_mesh
    monkeypatch.setattr(geometry, "_trimesh_arrays", lambda *a: (v0, f0))
    v3, f3 = geometry._cached_trimesh_arrays(dae, dae, "mesh")
    assert np.array_equal(f3, f0)
    assert os.path.getsize(entry) > 0


def test_sobol_points_are_scipys_and_read_back(cache, monkeypatch):
    """The multi-actuator workspace samples: scipy's scrambled Sobol points for (d, n, seed), from the cache
    on the next plan (importing scipy.stats costs ~0.3 s per plan)."""
    import warnings

    from scipy.stats import qmc

    from eegrasp.planner.workspace import sobol_points

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        ref = qmc.Sobol(d=4, scramble=True, seed=np.random.default_rng(7)).random(120)
    assert np.array_equal(sobol_points(4, 120, 7), ref)

    def no_draw(*_a, **_k):
        raise AssertionError("a hit must not draw")

    monkeypatch.setattr(qmc, "Sobol", no_draw)
    assert np.array_equal(sobol_points(4, 120, 7), ref)
    (entry,) = (cache / "sobol").glob("*.npz")
    with open(entry, "wb") as fh:
        np.savez(fh, u=ref * 2.0)  # outside [0, 1): rebuilt
    with pytest.raises(AssertionError, match="must not draw"):
        sobol_points(4, 120, 7)


def _entry(cache: Path) -> Path:
    (entry,) = (cache / "mesh-features").glob("*.npz")
    return entry


def test_hostile_entries_are_rebuilt_without_opening_or_allocating(cache, tmp_path):
    """A FIFO (would block a reader), a symlink (a write must not follow it), a compressed member (a
    zip bomb), a header declaring a huge array, a plain .npy and random bit flips: each is rebuilt
    from the vertices, nothing raises, and the symlink's target is left alone."""
    v = _icosahedron()
    fresh = touch.cached_mesh_parts(v)
    entry = _entry(cache)
    good = entry.read_bytes()
    with np.load(entry) as z:
        arrays = {k: z[k] for k in z.files}

    def rebuilt() -> None:
        _same_parts(touch.cached_mesh_parts(v), fresh)
        assert entry.is_file() and not entry.is_symlink() and entry.read_bytes() == good

    entry.unlink()
    os.mkfifo(entry)
    rebuilt()  # returns at once: only a regular file is opened
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    entry.unlink()
    entry.symlink_to(victim)
    rebuilt()
    assert victim.read_text() == "keep me"
    with open(entry, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    rebuilt()
    np.save(entry.with_suffix(".tmp.npy"), arrays["points"])
    os.replace(entry.with_suffix(".tmp.npy"), entry)
    rebuilt()
    # a member whose header claims 10^12 doubles while the file holds a few hundred
    buf = bytearray(good)
    at = buf.find(b"'shape': (")
    assert at > 0
    end = buf.find(b")", at)
    fake = b"'shape': (1000000, 1000000"
    buf[at:end] = fake + b" " * max(0, (end - at) - len(fake))
    entry.write_bytes(bytes(buf))
    rebuilt()
    for k in ("point_count", "face_count", "edge_count"):  # counts as floats: consistent shapes, wrong dtype
        with open(entry, "wb") as fh:
            np.savez(fh, **{**arrays, k: arrays[k].astype(float)})
        rebuilt()
    with open(entry, "wb") as fh:  # points at half precision: the same counts, other geometry
        np.savez(fh, **{**arrays, "points": arrays["points"].astype(np.float16)})
    rebuilt()
    import zipfile

    with zipfile.ZipFile(entry, "w") as zf:  # a member with bytes after its array (outside any CRC check)
        for k, a in arrays.items():
            data = io.BytesIO()
            np.save(data, a)
            zf.writestr(f"{k}.npy", data.getvalue() + (b"\0" * 8 if k == "points" else b""))
    rebuilt()
    with zipfile.ZipFile(entry, "w") as zf:  # thousands of members: refused by the end record's count
        for k in range(5000):
            zf.writestr(f"m{k}.npy", b"")
    rebuilt()
    rng = np.random.default_rng(5)
    for _ in range(150):  # single-bit flips anywhere: CRC, headers, directory, data
        flipped = bytearray(good)
        k = int(rng.integers(len(flipped)))
        flipped[k] ^= 1 << int(rng.integers(8))
        entry.write_bytes(bytes(flipped))
        got = touch.cached_mesh_parts(v)
        assert len(got) == len(fresh)
