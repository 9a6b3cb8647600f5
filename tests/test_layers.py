"""The C++ layers link only what they need (runtime/CMakeLists.txt, pipeline/*/CMakeLists.txt):
the baker and the Monte Carlo reference are built from the SH core and the shared Embree ray
tracer, so their extension modules must not depend on any GL, windowing or OpenEXR library,
while the runtime extension does load them (which shows the check can fail). Neither the
runtime extension nor prt-demo links OSMesa (Mesa's CPU rasteriser, with LLVM behind it):
it is loaded only when its backend is asked for, so the runtime starts on a GPU machine
without Mesa (the OSMesa backend itself is tested in test_render.py)."""

import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import pytest

GRAPHICS_OR_IMAGE = re.compile(r"lib(EGL|GL|GLX|OSMesa|OpenEXR|Iex|IlmThread|Imath|glfw|png)[-.\w]*\.so")


def shared_libraries(module: str) -> list[str]:
    spec = importlib.util.find_spec(module)
    assert spec is not None and spec.origin, f"{module} is not built"
    output = subprocess.run(["ldd", spec.origin], check=True, capture_output=True, text=True).stdout
    return [line.split()[0] for line in output.splitlines() if line.strip()]


pytestmark = pytest.mark.skipif(shutil.which("ldd") is None, reason="ldd is not available")


@pytest.mark.parametrize("module", ["prt._baker", "prt._ground_truth"])
def test_pipeline_extensions_do_not_load_gl_or_openexr(module):
    libraries = shared_libraries(module)
    assert any("embree" in name for name in libraries), f"{module} should trace with Embree: {libraries}"
    forbidden = [name for name in libraries if GRAPHICS_OR_IMAGE.search(name)]
    assert not forbidden, f"{module} pulls in {forbidden}"


def test_runtime_extension_loads_gl_and_openexr():
    libraries = shared_libraries("prt._runtime")
    found = {match.group(1) for name in libraries if (match := GRAPHICS_OR_IMAGE.search(name))}
    assert {"EGL", "OpenEXR"} <= found, libraries


def test_the_runtime_does_not_link_mesas_cpu_rasteriser():
    demo = Path(__file__).resolve().parents[1] / "build" / "python" / "runtime" / "prt-demo"
    assert demo.exists(), f"{demo} is missing: build with scripts/bootstrap.sh"
    for binary in (importlib.util.find_spec("prt._runtime").origin, str(demo)):
        output = subprocess.run(["ldd", binary], check=True, capture_output=True, text=True).stdout
        linked = [line.split()[0] for line in output.splitlines() if line.strip()]
        assert not [name for name in linked if "OSMesa" in name or "LLVM" in name], (binary, linked)
