"""The README's Python example runs and prints what it says."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) == 1
    exec(compile(blocks[0], "README.md", "exec"), {})
    u0, _range = capsys.readouterr().out.split(" ", 1)
    assert 0.8 < float(u0) < 0.9  # slip at the moving wall: u(0) < u_w


def test_readme_lists_the_two_commands():
    text = README.read_text()
    assert "make demo" in text and "make test" in text
