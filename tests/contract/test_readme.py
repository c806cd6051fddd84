"""The README's curl walkthrough, run as written against a live server."""

from __future__ import annotations

import re
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from tests.contract.live import ROOT


def walkthrough_blocks() -> list[str]:
    """The ``sh`` code blocks of the README's Walkthrough section, in order."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Walkthrough", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```sh\n(.*?)```", section, flags=re.S)


@pytest.mark.skipif(shutil.which("curl") is None, reason="curl is not installed")
def test_readme_walkthrough(tmp_path: Path, live_servers: Callable[..., str]) -> None:
    blocks = walkthrough_blocks()
    assert len(blocks) >= 2
    url = live_servers()  # shared (tests/conftest.py): the walkthrough only adds jobs
    script = "set -euo pipefail\n" + "\n".join(blocks).replace("localhost:8000", url[7:])
    out = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    assert '"status":"feasible"' in out.stdout.replace(" ", "")
    assert '"verdict":"satisfied"' in out.stdout.replace(" ", "")
    assert (tmp_path / "paper.tck").read_text().startswith("# TBA exported")
    assert "MITL: satisfied" in out.stdout and "event: end" in out.stdout
    assert (tmp_path / "workspace.png").read_bytes().startswith(b"\x89PNG")
    assert (tmp_path / "tube.png").read_bytes().startswith(b"\x89PNG")
