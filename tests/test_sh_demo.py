"""The main command's SH demonstration runs end to end and reports the pinned Gaunt
counts, the window search and the rotation check; bad arguments exit with a usage error."""

import pytest

from prt.cli import sh_demo


def test_demo_runs(capsys):
    assert sh_demo.main(["--size", "32"]) == 0
    out = capsys.readouterr().out
    assert "[25, 77, 238, 549, 1196, 2300]" in out
    assert "non-negative Hann window" in out


def test_demo_rejects_tiny_images(capsys):
    with pytest.raises(SystemExit) as exit_info:
        sh_demo.main(["--size", "2"])
    assert exit_info.value.code == 2
    assert "--size" in capsys.readouterr().err
