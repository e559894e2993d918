"""Atomic result files: content, no temp file left behind, and the usual file mode."""

from __future__ import annotations

import os
import stat

from uav_torchrl.files import atomic_write


def test_atomic_write_replaces_the_file_with_the_umask_mode(tmp_path):
    path = tmp_path / "sub" / "result.csv"
    atomic_write(path, "a,b\n")
    atomic_write(path, "a,b\n1,2\n")
    assert path.read_text() == "a,b\n1,2\n"
    assert [p.name for p in path.parent.iterdir()] == ["result.csv"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
