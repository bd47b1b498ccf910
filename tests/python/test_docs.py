"""docs/python.md's API reference is the module's docstrings (scripts/python_reference.py), and
its ten-line example runs."""
import re
import subprocess
import sys

from conftest import SOURCE


def test_the_api_reference_is_current():
    done = subprocess.run([sys.executable, str(SOURCE / "scripts" / "python_reference.py"), "--check", str(SOURCE / "docs" / "python.md")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_ten_line_examples_run(tmp_path):
    for page in ("docs/python.md", "README.md"):
        text = (SOURCE / page).read_text()
        code = re.search(r"```python\n(import granite\n.*?)```", text, re.S).group(1)
        assert len(code.strip().splitlines()) <= 12, page
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=SOURCE, timeout=300)
        assert done.returncode == 0, (page, done.stderr)
        assert re.search(r"peak q/p = 0\.[5-9]", done.stdout), (page, done.stdout)
