"""The cooker over a corpus of 3D model files that no one on this project wrote
(tests/corpus.toml; tests/corpus.md says where they come from):
- each entry either cooks (exit 0, and `prt-cook info` accepts the bundle) or is refused
  (exit 1, exactly one `prt-cook: ` line on stderr naming the mesh file, and the extension
  or version where the entry says so; no traceback, no bundle), as the entry
  expects: expectations are what a correct importer does, not what today's cooker does;
- generated entries are made into tmp_path from a corpus file by the entry's command
  (gltfpack, dd) before the cook;
- the corpus itself is well formed, every package it uses is in scripts/bootstrap.sh, and
  each licence and copyright holder is quoted from the package's copyright file.
The files are installed by Debian packages (scripts/bootstrap.sh): a missing one fails."""

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import tomli_w

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CORPUS = HERE / "corpus.toml"
BOOTSTRAP = ROOT / "scripts" / "bootstrap.sh"
COOK_TIMEOUT = 60  # seconds for one cook (and for one `info`)
ESSENTIAL = {"coreutils"}  # Debian Essential packages: always installed, not in bootstrap.sh
FORMATS = {"gltf": ".gltf", "glb": ".glb", "obj": ".obj", "ply": ".ply"}
COMMON_KEYS = {"name", "package", "format", "features", "licence", "copyright", "expect", "reason"}
FILE_KEYS = COMMON_KEYS | {"path", "error_mentions"}
GENERATED_KEYS = COMMON_KEYS | {"source", "source_package", "command", "output", "error_mentions"}

with CORPUS.open("rb") as _file:
    CORPUS_DATA = tomllib.load(_file)
PACKAGES = CORPUS_DATA.get("packages", {})
ENTRIES = CORPUS_DATA.get("entries", [])


def missing(what: str, package: str) -> None:
    pytest.fail(f"{what} is missing: the mesh corpus (tests/corpus.toml) needs the Debian package {package}; "
                "run scripts/bootstrap.sh (CI installs it)", pytrace=False)


def require_file(path: str, package: str) -> Path:
    found = Path(path)
    if not found.is_file():
        missing(str(found), package)
    return found


def corpus_file(entry: dict, directory: Path) -> Path:
    """The entry's mesh file: installed by its package, or generated into `directory`."""
    if "path" in entry:
        return require_file(entry["path"], entry["package"])
    source = require_file(entry["source"], entry["source_package"])
    tool = entry["command"][0]
    if shutil.which(tool) is None:
        missing(f"the command {tool}", entry["package"])
    output = directory / entry["output"]
    command = [part.replace("{source}", str(source)).replace("{output}", str(output)) for part in entry["command"]]
    made = subprocess.run(command, capture_output=True, text=True, timeout=COOK_TIMEOUT)
    if made.returncode != 0 or not output.is_file():
        pytest.fail(f"generating {entry['output']} failed (exit {made.returncode}): {' '.join(command)}\n"
                    f"{made.stdout}{made.stderr}", pytrace=False)
    return output


def write_manifest(directory: Path, mesh: Path) -> Path:
    manifest = directory / "scene.toml"
    manifest.write_text(tomli_w.dumps({
        "lightmap": {"resolution": [64, 64]},
        "visibility": {"order": 2, "rays_per_texel": 16},
        "materials": [{"name": "m"}],
        "meshes": [{"file": str(mesh), "material": "m"}],
    }))
    return manifest


def run_cook(*arguments) -> subprocess.CompletedProcess:
    environment = dict(os.environ)
    environment.pop("PRT_COOK_TRACEBACK", None)
    command = [sys.executable, "-m", "prt.cli.cook", *map(str, arguments)]
    try:
        return subprocess.run(command, capture_output=True, text=True, timeout=COOK_TIMEOUT, env=environment)
    except subprocess.TimeoutExpired:
        pytest.fail(f"`prt-cook {' '.join(map(str, arguments))}` ran past {COOK_TIMEOUT} s", pytrace=False)


def error_summary(stderr: str) -> str:
    """The first error line, or a traceback's last line: what a failure message shows."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    if "Traceback" in stderr:
        return "traceback: " + lines[-1]
    errors = [line for line in lines if line.startswith("prt-cook: ")]
    return (errors or lines or ["(nothing on stderr)"])[0]


@pytest.mark.slow
@pytest.mark.parametrize("entry", ENTRIES, ids=[entry["name"] for entry in ENTRIES])
def test_corpus_entry(entry, tmp_path):
    mesh = corpus_file(entry, tmp_path)
    output = tmp_path / "out.prtb"
    cooked = run_cook(write_manifest(tmp_path, mesh), "-o", output, "--quiet")
    what = f"{entry['name']} ({mesh}) should be {entry['expect']}: {entry['reason']}"
    if entry["expect"] == "cooks":
        assert cooked.returncode == 0, f"{what}\nexit {cooked.returncode}: {error_summary(cooked.stderr)}"
        assert "Traceback" not in cooked.stderr, f"{what}\n{cooked.stderr}"
        info = run_cook("info", output)
        assert info.returncode == 0, f"{what}\n`prt-cook info` exit {info.returncode}: {error_summary(info.stderr)}"
    else:
        lines = cooked.stderr.splitlines()
        assert cooked.returncode == 1, f"{what}\nexit {cooked.returncode}: {error_summary(cooked.stderr)}"
        assert "Traceback" not in cooked.stderr, f"{what}\n{cooked.stderr}"
        assert len(lines) == 1 and lines[0].startswith("prt-cook: "), f"{what}\nstderr:\n{cooked.stderr}"
        # docs/cooker.md: the one line names the file and the problem (here: the mesh file)
        assert mesh.name in lines[0], f"{what}\nthe error does not name {mesh.name}: {lines[0]}"
        if "error_mentions" in entry:
            assert entry["error_mentions"] in lines[0], f"{what}\nthe error does not name " \
                                                        f"{entry['error_mentions']}: {lines[0]}"
        assert not output.exists(), f"{what}\na refused cook left {output}"
        assert not list(tmp_path.glob(".out.prtb*")), f"{what}\na refused cook left a temporary file"


def bootstrap_packages() -> set[str]:
    text = BOOTSTRAP.read_text()
    block = re.search(r"^apt_packages=\((.*?)^\)", text, re.S | re.M)
    assert block, "scripts/bootstrap.sh has no apt_packages=( ... ) array"
    return {word for line in block.group(1).splitlines() for word in line.split("#", 1)[0].split()}


def test_corpus_is_well_formed():
    names = [entry.get("name") for entry in ENTRIES]
    assert len(ENTRIES) >= 30 and len(set(names)) == len(names), "entry names must be unique"
    for entry in ENTRIES:
        name = entry.get("name", "?")
        generated = "command" in entry
        allowed, required = (GENERATED_KEYS, GENERATED_KEYS) if generated else (FILE_KEYS, FILE_KEYS)
        required = required - {"error_mentions"}
        assert set(entry) <= allowed, f"{name}: unknown keys {sorted(set(entry) - allowed)}"
        assert set(entry) >= required, f"{name}: missing keys {sorted(required - set(entry))}"
        assert re.fullmatch(r"[a-z0-9][a-z0-9.-]*", name), f"{name}: a name is lower-case letters, digits, . and -"
        assert entry["expect"] in {"cooks", "refused"}, f"{name}: expect is 'cooks' or 'refused'"
        assert "error_mentions" not in entry or entry["expect"] == "refused", f"{name}: error_mentions needs refused"
        assert entry["reason"].strip() and entry["licence"].strip() and entry["copyright"].strip(), name
        assert isinstance(entry["features"], list) and entry["features"], f"{name}: features is a non-empty list"
        file = entry["output"] if generated else entry["path"]
        assert Path(file).suffix.lower() == FORMATS[entry["format"]], f"{name}: format does not match {file}"
        if generated:
            assert "{output}" in " ".join(entry["command"]), f"{name}: the command must write {{output}}"
            assert Path(entry["source"]).is_absolute() and "/" not in entry["output"], name
        else:
            assert Path(entry["path"]).is_absolute(), f"{name}: path is the installed absolute path"
    expected = {entry["expect"] for entry in ENTRIES}
    assert expected == {"cooks", "refused"}, "the corpus needs entries of both classes"


def test_corpus_packages_are_installed_by_bootstrap():
    wanted = bootstrap_packages()
    used = {entry[key] for entry in ENTRIES for key in ("package", "source_package") if key in entry}
    absent = sorted(used - wanted - ESSENTIAL)
    assert not absent, f"add {absent} to apt_packages in scripts/bootstrap.sh (the corpus uses them)"


def copyright_stanzas(text: str) -> list[tuple[str, str]]:
    """(Copyright field, License name) of each stanza of a machine-readable debian/copyright."""
    stanzas = []
    for stanza in re.split(r"\n\s*\n", text):
        holder = re.search(r"^Copyright:(.*(?:\n[ \t].*)*)", stanza, re.M)
        licence = re.search(r"^License:[ \t]*(\S.*)$", stanza, re.M)
        if holder and licence:
            stanzas.append((" ".join(holder.group(1).split()), licence.group(1).strip()))
    return stanzas


def test_corpus_licences_are_quoted_from_the_copyright_files():
    """Each entry's copyright holder and licence name are one stanza of its file's package's
    /usr/share/doc/<package>/copyright (for a generated entry, its source's package)."""
    for entry in ENTRIES:
        package = entry.get("source_package", entry["package"])
        copyright_file = PACKAGES.get(package, {}).get("copyright_file", f"/usr/share/doc/{package}/copyright")
        stanzas = copyright_stanzas(require_file(copyright_file, package).read_text())
        assert any(entry["copyright"] in holder and entry["licence"] == licence for holder, licence in stanzas), \
            f"{entry['name']}: no stanza of {copyright_file} has Copyright {entry['copyright']!r} " \
            f"and License {entry['licence']!r}"
