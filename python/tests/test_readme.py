# SPDX-License-Identifier: BSD-2-Clause
"""The README's example runs as written and produces its picture."""
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def readme_example():
    path = os.path.join(HERE, "..", "README.md")
    if not os.path.exists(path):  # the suite may run from a copy of tests/
        path = os.environ["PA10_README"]
    with open(path) as f:
        blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
    return blocks[0]


def test_readme_example(tmp_path):
    code = readme_example()
    assert len(code.splitlines()) <= 20
    r = subprocess.run([sys.executable, "-c", code], cwd=str(tmp_path), capture_output=True,
                       text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr
    assert re.match(r"W2 at -?[0-9.]+ deg", r.stdout)
    with open(tmp_path / "sine.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "sine.csv") as f:
        assert sum(1 for _ in f) > 4000
