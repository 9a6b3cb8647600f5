"""A paged lightmap is held one page at a time. What must hold: each page's coefficients go to
the stage cache as its bake ends (one "bake_page" entry a page; the bake's own entry keeps no
coefficients), the bundle is streamed from them page by page and is the same file as one
encoded from the whole array, a cook stopped after some pages bakes only the rest when run
again and gives the same bytes as an uninterrupted cook, and a page with a NaN or of the
wrong shape is refused by name."""

from __future__ import annotations

import io

import numpy as np
import pytest

from prt.bundle import Bundle, BundleError, EncodedBundle, PagedArray, encode_bundle, read_bundle
from prt.cook import cook

SCENE = ('[lightmap]\ntexels_per_metre = 8\nmax_page_size = 64\n'
         '[visibility]\norder = 3\nrays_per_texel = 16\n'
         '[[materials]]\nname = "m"\n[[meshes]]\nprimitive = "plane"\nsize = [12.0, 12.0]\n'
         '[[meshes]]\nprimitive = "box"\nsize = [3.0, 3.0, 3.0]\ntranslation = [0.0, 1.5, 0.0]\n')


def _dense(bundle: Bundle) -> Bundle:
    if bundle.representation_sets is None:
        bundle.visibility = np.asarray(bundle.visibility)
    return bundle


# the same scene with a mesh stored at its vertices: the lightmap is the first of two
# representation sets (format 1.5), its pages streamed the same way
WITH_VERTICES = SCENE + ('[[meshes]]\nprimitive = "box"\nsize = [0.5, 2.0, 0.5]\ntranslation = [4.0, 1.0, 4.0]\n'
                         'visibility_at = "vertices"\n')


@pytest.mark.parametrize("scene", [SCENE, WITH_VERTICES], ids=["lightmap", "with a vertex set"])
def test_pages_are_cached_as_they_bake_and_streamed_into_the_bundle(tmp_path, scene):
    """Each page's entry in the cache, none of the bake's own; the bundle streamed from them
    is the file a dense encoding gives; a re-cook from the cache gives it again."""
    manifest = tmp_path / "scene.toml"
    manifest.write_text(scene)
    summary = cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache")
    assert summary.pages > 1
    assert len(list((tmp_path / "cache" / "bake_page").glob("*.npz"))) == summary.pages
    (entry,) = (tmp_path / "cache" / "bake").glob("*.npz")
    with np.load(entry) as stored:
        assert "coefficients" not in stored.files and stored["validity"].shape[0] == summary.pages
    written = (tmp_path / "paged.prtb").read_bytes()
    if scene is WITH_VERTICES:
        assert [item.kind for item in read_bundle(tmp_path / "paged.prtb").representation_sets] == ["raw", "vertex"]
    assert encode_bundle(_dense(read_bundle(tmp_path / "paged.prtb"))) == written
    again = cook(manifest, tmp_path / "again.prtb", cache_dir=tmp_path / "cache")  # every page from the cache
    assert "bake" in again.cache_hits and (tmp_path / "again.prtb").read_bytes() == written
    # the same bundle cooked onto itself: written once to a temporary file, found identical,
    # and the file (and its timestamp) left alone, with no temporary file left behind
    before = (tmp_path / "paged.prtb").stat().st_mtime_ns
    same = cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache")
    assert not same.wrote and (tmp_path / "paged.prtb").stat().st_mtime_ns == before
    assert sorted(path.name for path in tmp_path.glob(".*")) == []


def test_a_cook_stopped_between_pages_bakes_only_the_rest(tmp_path, monkeypatch):
    from prt.cook import distributed

    manifest = tmp_path / "scene.toml"
    manifest.write_text(SCENE)
    cook(manifest, tmp_path / "fresh.prtb", cache_dir=tmp_path / "fresh-cache")
    baked = []
    bake_page = distributed.bake_page

    def stop_at_the_second_page(scene, settings, page, progress, samples):
        if page == 1 and not baked.count("stopped"):
            baked.append("stopped")
            raise KeyboardInterrupt
        baked.append(page)
        return bake_page(scene, settings, page, progress, samples)

    monkeypatch.setattr(distributed, "bake_page", stop_at_the_second_page)
    with pytest.raises(KeyboardInterrupt):
        cook(manifest, tmp_path / "resumed.prtb", cache_dir=tmp_path / "cache")
    assert baked == [0, "stopped"] and not (tmp_path / "resumed.prtb").exists()
    summary = cook(manifest, tmp_path / "resumed.prtb", cache_dir=tmp_path / "cache")
    assert baked[2:] == list(range(1, summary.pages))  # page 0 came from the stopped cook's cache entry
    assert (tmp_path / "resumed.prtb").read_bytes() == (tmp_path / "fresh.prtb").read_bytes()


def test_streamed_pages_are_checked(tmp_path):
    manifest = tmp_path / "scene.toml"
    manifest.write_text(SCENE)
    cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache")
    bundle = read_bundle(tmp_path / "paged.prtb")
    pages = np.asarray(bundle.visibility)
    streamed = PagedArray(len(pages), pages.shape[1:], pages.dtype, lambda page: pages[page])
    assert np.array_equal(np.asarray(streamed), pages) and streamed.shape == pages.shape
    assert np.array_equal(streamed.astype(np.float32).page(1), pages[1].astype(np.float32))
    bundle.visibility = streamed
    # one pass into a file (CRCs taken on the way, head written again), two passes otherwise
    written = io.BytesIO()
    EncodedBundle(bundle).write(written)
    assert written.getvalue() == EncodedBundle(bundle).tobytes() == (tmp_path / "paged.prtb").read_bytes()
    broken = pages.copy()
    broken[1, 3, 4, 0] = np.nan
    bundle.visibility = PagedArray(len(pages), pages.shape[1:], pages.dtype, lambda page: broken[page])
    for encode in (lambda encoded: encoded.write(io.BytesIO()), lambda encoded: encoded.sha256()):
        with pytest.raises(BundleError, match="page 1 contains NaN"):
            encode(EncodedBundle(bundle))
    bundle.visibility = PagedArray(len(pages), pages.shape[1:], pages.dtype, lambda page: pages[page][:-1])
    with pytest.raises(BundleError, match="page 0 is"):
        EncodedBundle(bundle).tobytes()
    bundle.visibility = PagedArray(len(pages) + 1, pages.shape[1:], pages.dtype, lambda page: pages[0])
    with pytest.raises(BundleError, match="raw visibility pages"):
        EncodedBundle(bundle)
