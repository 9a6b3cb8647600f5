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


def _never_whole(self, dtype=None, copy=None):
    raise AssertionError(f"a paged array of {self.shape} read whole")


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

    def stop_at_the_second_page(scene, settings, page, progress, samples, **options):
        if page == 1 and not baked.count("stopped"):
            baked.append("stopped")
            raise KeyboardInterrupt
        baked.append(page)
        return bake_page(scene, settings, page, progress, samples, **options)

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


@pytest.mark.parametrize("block", [1000, 5000], ids=["blocks across pages", "pages smaller than a block"])
@pytest.mark.parametrize("method", ["pca", "cpca"])
def test_compressing_pages_gives_what_the_whole_array_gives(monkeypatch, method, block):
    """PCA and CPCA of a PagedArray read it a whole pass at a time, page after page, one
    page in memory, and give the same bytes (mean, basis, weights, clusters) as the whole
    array, also where a block of texels straddles two pages or covers several."""
    from prt.cook import pca

    rng = np.random.default_rng(7)
    basis = rng.standard_normal((3, 9))
    pages = (rng.standard_normal((3, 37, 41, 3)) @ basis + 0.01 * rng.standard_normal((3, 37, 41, 9)))
    pages = pages.astype(np.float32)
    validity = rng.random((3, 37, 41)) > 0.2
    read = []
    paged = PagedArray(3, pages.shape[1:], np.float32, lambda number: (read.append(number), pages[number])[1])
    monkeypatch.setattr(pca, "TEXELS_PER_BLOCK", block)
    monkeypatch.setattr(PagedArray, "__array__", _never_whole)
    if method == "pca":
        whole, streamed = (pca.visibility_pca(source, validity, 4, weights_dtype=np.float16)
                           for source in (pages, paged))
        fields = ("mean", "basis", "weights")
        assert read == [0, 1, 2] * 3  # the mean, the covariance, the weights
    else:
        whole, streamed = (pca.visibility_cpca(source, validity, 3, 2, weights_dtype=np.float16)
                           for source in (pages, paged))
        fields = ("means", "bases", "weights", "clusters")
        assert len(read) >= 3 * 6 and read == [0, 1, 2] * (len(read) // 3)
        assert whole.rmse == streamed.rmse
    for name in fields:
        assert np.array_equal(getattr(whole, name), getattr(streamed, name)), name


def test_bilinear_reads_of_pages_are_those_of_the_whole_array(monkeypatch):
    from prt.cook import representation

    rng = np.random.default_rng(5)
    pages = rng.standard_normal((3, 8, 10, 4)).astype(np.float32)
    uv, page = rng.random((500, 2)), rng.integers(0, 3, 500)
    monkeypatch.setattr(PagedArray, "__array__", _never_whole)
    paged = PagedArray(3, pages.shape[1:], np.float32, lambda number: pages[number])
    assert np.array_equal(representation.bilinear(paged, uv, page), representation.bilinear(pages, uv, page))


PCA = SCENE.replace("rays_per_texel = 16\n", "rays_per_texel = 16\npca_components = 4\n")
CHOSEN = SCENE.replace("order = 3\n", 'order = "auto"\npca_components = "auto"\nerror_budget = 0.05\n')
PER_MESH = SCENE.replace("order = 3\n", 'order = "auto"\npca_components = "cpca"\nrepresentation = "per_mesh"\n'
                                         'error_budget = 0.05\n')
VERTICES_PCA = WITH_VERTICES.replace("rays_per_texel = 16\n", "rays_per_texel = 16\npca_components = 4\n")


@pytest.mark.parametrize("scene", [PCA, CHOSEN, PER_MESH, VERTICES_PCA],
                         ids=["pca", "selection", "per-mesh sets with cpca", "vertex set beside pca"])
def test_a_paged_bake_is_never_read_whole(tmp_path, monkeypatch, scene):
    """With a PagedArray's whole-array read refused, a paged cook that compresses, selects,
    cooks per-mesh sets or a vertex set still completes, and its bundle reads back."""
    manifest = tmp_path / "scene.toml"
    manifest.write_text(scene)
    monkeypatch.setattr(PagedArray, "__array__", _never_whole)
    summary = cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache")
    assert summary.pages > 1
    monkeypatch.undo()
    bundle = read_bundle(tmp_path / "paged.prtb")
    if scene is PCA:  # the weights chunk, streamed a page at a time, holds the whole array's layers
        from prt.bundle.writer import to_layers

        assert bundle.pca.weights.shape[:1] == (summary.pages,)
        assert to_layers(bundle.pca.weights).tobytes() in (tmp_path / "paged.prtb").read_bytes()


def test_the_memory_check_counts_one_page_at_a_time(tmp_path, monkeypatch):
    """A paged lightmap is baked and read a page at a time, so the memory check asks for one
    page's bake (and a byte a texel of validity for the others), not for the level's pages
    together: memory for one page but not for three lets the cook run; less than a page
    refuses it, naming the pages."""
    from prt.cook import CookError, cooker

    manifest = tmp_path / "scene.toml"
    manifest.write_text(SCENE)
    one_page = cooker.estimated_bake_bytes(64, 64, 3, 1)
    assert cooker.estimated_bake_bytes(64, 64, 3, 1, pages=3) < 1.1 * one_page
    monkeypatch.setattr(cooker, "available_memory", lambda: int(2 * one_page))  # 0.8 x 2 pages: 1.6 pages' worth
    assert cook(manifest, tmp_path / "paged.prtb", cache_dir=tmp_path / "cache").pages == 3
    monkeypatch.setattr(cooker, "available_memory", lambda: int(one_page))
    with pytest.raises(CookError, match=r"scene.toml: a \d+-page 64x64 lightmap at order 3 needs about"):
        cook(manifest, tmp_path / "refused.prtb", cache_dir=tmp_path / "cache-refused")


def test_a_converted_paged_array_is_streamed_a_layer_at_a_time():
    """The writer reads a PagedArray converted with astype as its unconverted pages and
    converts each layer as it writes it (the whole converted page is never made): the bytes
    of the whole array converted and laid out at once, and a float32 value beyond float16's
    range refused as infinite."""
    from prt.bundle.writer import _StreamedChunk, to_layers

    rng = np.random.default_rng(2)
    pages = rng.standard_normal((3, 5, 7, 9)).astype(np.float32)  # three layers, the last one padded
    converted = PagedArray(3, pages.shape[1:], np.float32, lambda number: pages[number]).astype(np.float16)

    def whole_page(number):
        raise AssertionError("a converted page made whole")

    converted._load = whole_page
    chunk = _StreamedChunk("raw visibility", [converted], np.float16)
    streamed = b"".join(bytes(piece) for piece in chunk.pieces(checked=True))
    assert streamed == to_layers(pages.astype(np.float16)).tobytes() and len(streamed) == len(chunk)
    pages[2, 1, 1, 8] = 1e6
    with pytest.raises(BundleError, match="page 2 contains NaN or infinite values"):
        chunk.crc()
