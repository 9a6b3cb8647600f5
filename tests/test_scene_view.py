"""prt.render.bundle_view (runtime/gl/include/prt/scene_view.h), the camera prt-demo and
prt-contact-sheet look through:
- a bundle's camera hint (metadata "camera": eye, target, fov) is used as given, to float
  rounding of its orbit form, and turning it keeps the distance to the target;
- without a hint, or with one that is unusable (named in `note`), the geometry is framed:
  every corner of the vertex bounding box projects inside 90% of both fields of view and
  one touches that border (the nearest such distance), for wide, square and tall images;
- a missing or broken bundle raises BundleError naming the file; a bad aspect ValueError."""

import dataclasses
import math

import numpy as np
import pytest

import prt
from prt.bundle import BundleError, write_bundle
from bundle_samples import sample_bundle


def box_bundle(path, camera=None, scale=(4.0, 3.0, 2.0), offset=(-1.0, 0.5, 3.0)):
    """The sample grid bent into a saddle, scaled and moved, so its bounds are a real box."""
    bundle = sample_bundle()
    positions = bundle.positions.copy()
    positions[:, 1] = positions[:, 0] * positions[:, 2]  # 0..1 over the grid
    positions = positions * np.float32(scale) + np.float32(offset)
    metadata = dict(bundle.metadata)
    if camera is not None:
        metadata["camera"] = camera
    write_bundle(path, dataclasses.replace(bundle, positions=positions.astype(np.float32), metadata=metadata))
    return path, positions


def look_at_ndc(points, eye, target, fov_degrees, aspect):
    """Normalised device x, y of world points for a +Y-up look-at camera (independent of the C++)."""
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    relative = np.asarray(points, float) - eye
    depth = relative @ forward
    assert np.all(depth > 0)
    tan_half = math.tan(math.radians(fov_degrees) / 2)
    return (relative @ right) / (depth * tan_half * aspect), (relative @ up) / (depth * tan_half)


def test_camera_hint_is_used(tmp_path):
    camera = {"eye": [6.0, 4.0, 9.0], "target": [0.5, 1.0, 2.0], "fov": 35.0}
    path, _ = box_bundle(tmp_path / "hinted.prtb", camera)
    view = prt.bundle_view(str(path))
    assert isinstance(view, prt.render.OrbitView)
    assert view.source == "bundle camera" and view.note == ""
    seen = view.camera()
    assert isinstance(seen, prt.render.Camera)
    np.testing.assert_allclose(seen.eye, camera["eye"], rtol=1e-6)
    np.testing.assert_allclose(seen.target, camera["target"], rtol=1e-6)
    assert seen.vertical_fov_degrees == pytest.approx(35.0) == view.vertical_fov_degrees
    distance = np.linalg.norm(np.subtract(camera["eye"], camera["target"]))
    assert view.distance == pytest.approx(distance, rel=1e-6)
    turned = view.camera(yaw=view.yaw + 1.0)
    assert np.linalg.norm(np.subtract(turned.eye, turned.target)) == pytest.approx(distance, rel=1e-6)
    assert turned.eye[1] == pytest.approx(camera["eye"][1], rel=1e-6)  # an orbit about the vertical
    np.testing.assert_allclose(prt.render.orbit_camera(view, view.yaw + 1.0, view.pitch).eye, turned.eye)
    assert 0 < seen.near_plane < distance < seen.far_plane


@pytest.mark.parametrize("aspect", [16 / 9, 1.0, 0.5])
@pytest.mark.parametrize("camera, note", [
    (None, "no camera in the metadata"),
    ({"eye": [1, 2], "target": [0, 0, 0]}, "camera eye/target are not three finite numbers each"),
    ({"eye": [1, 2, 3], "target": [0, 0, 0], "fov": 1.0}, "camera fov is not a number of degrees in 5..170"),
    ({"eye": [1, 2, 3], "target": [1, 2, 3]}, "camera eye and target coincide"),
])
def test_geometry_is_framed_tightly(tmp_path, aspect, camera, note):
    path, positions = box_bundle(tmp_path / "box.prtb", camera)
    view = prt.bundle_view(str(path), aspect=aspect)
    assert view.source == "framed bounds" and view.note == note
    camera = view.camera()
    low, high = positions.min(axis=0), positions.max(axis=0)
    np.testing.assert_allclose(camera.target, (low + high) / 2, rtol=1e-6)
    corners = np.array([[(high if (c >> a) & 1 else low)[a] for a in range(3)] for c in range(8)])
    x, y = look_at_ndc(corners, camera.eye, camera.target, camera.vertical_fov_degrees, aspect)
    extent = np.maximum(np.abs(x), np.abs(y)) / 0.9
    assert extent.max() == pytest.approx(1.0, abs=1e-5)  # the nearest distance that fits: one corner on the border
    distance = np.linalg.norm(np.subtract(camera.eye, camera.target))
    assert camera.near_plane < np.min(np.linalg.norm(corners - np.asarray(camera.eye), axis=1))
    assert camera.far_plane > 2 * distance


def test_errors(tmp_path):
    with pytest.raises(BundleError, match="missing.prtb"):
        prt.bundle_view(str(tmp_path / "missing.prtb"))
    path, _ = box_bundle(tmp_path / "box.prtb")
    (tmp_path / "short.prtb").write_bytes(path.read_bytes()[:200])
    with pytest.raises(BundleError, match="short.prtb"):
        prt.bundle_view(str(tmp_path / "short.prtb"))
    with pytest.raises(ValueError, match="aspect"):
        prt.bundle_view(str(path), aspect=0.0)


def test_renderer_takes_a_camera_or_its_fields(make_renderer, sample_bundle_path):
    """Renderer.set_camera(Camera) draws what set_camera(eye=..., target=..., ...) draws."""
    renderer = make_renderer(48, 32)
    renderer.load_bundle(str(sample_bundle_path))
    camera = prt.render.Camera(eye=(0.5, 2.0, 2.5), target=(0.5, 0.0, 0.5), vertical_fov_degrees=45.0)
    renderer.set_camera(camera)
    through_camera = renderer.render_image("uv0")
    renderer.set_camera(eye=camera.eye, target=camera.target, fov=45.0)
    np.testing.assert_array_equal(renderer.render_image("uv0"), through_camera)
    assert "eye=(0.5, 2.0, 2.5)" in repr(camera)
