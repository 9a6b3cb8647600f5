"""Shared fixtures: headless renderers (one per size and backend for the whole session),
the cooked open plane of render_reference.py, and a written sample bundle. Helpers that
tests share live in modules beside this one (reference.py, render_reference.py,
bundle_samples.py), never in other test files."""

from __future__ import annotations

import pytest

import prt
from bundle_samples import sample_bundle
from prt.bundle import write_bundle
from render_reference import cook_open_plane


@pytest.fixture(scope="session")
def make_renderer():
    """make_renderer(width, height, backend="egl") -> a prt.Renderer shared by the session.

    GL contexts are costly to create, so a renderer is made once per size and backend; a
    test sets what it draws with (bundle, camera, lighting, cosine order) itself."""
    renderers: dict[tuple[int, int, str], prt.Renderer] = {}

    def make(width: int, height: int, backend: str = "egl") -> prt.Renderer:
        key = (width, height, backend)
        if key not in renderers:
            renderers[key] = prt.Renderer(width=width, height=height, backend=backend)
        renderer = renderers[key]
        renderer.cosine_order = 3 if renderer.lighting_order else renderer.cosine_order
        renderer.base_level_only = False
        return renderer

    return make


@pytest.fixture(scope="session")
def open_plane(tmp_path_factory):
    """open_plane(albedo, order, pca_components) -> path of the cooked open plane
    (render_reference.cook_open_plane), cooked once per setting for the session."""
    cooked: dict[tuple[float, int, int], object] = {}

    def plane(albedo: float, order: int, pca_components: int):
        key = (albedo, order, pca_components)
        if key not in cooked:
            directory = tmp_path_factory.mktemp(f"plane-{albedo:g}-{order}-{pca_components}")
            cooked[key] = cook_open_plane(directory, albedo, order=order, pca_components=pca_components)
        return cooked[key]

    return plane


@pytest.fixture(scope="session")
def sample_bundle_path(tmp_path_factory):
    """bundle_samples.sample_bundle() written once; tests only read it."""
    path = tmp_path_factory.mktemp("sample") / "sample.prtb"
    write_bundle(path, sample_bundle())
    return path
