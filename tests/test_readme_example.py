"""The README's "Your own domain" example runs as it is printed."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_your_own_domain_example_runs_and_learns(capsys):
    section = README.read_text().split("## Your own domain", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md (Your own domain)", "exec"), {"__name__": "readme_example"})
    assert "urgent" in capsys.readouterr().out


def test_the_rl_example_runs_as_printed(capsys):
    import json
    import subprocess
    import sys

    section = README.read_text().split("## Use it from RL code", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md (Use it from RL code)", "exec"), {"__name__": "readme_example"})
    printed = capsys.readouterr().out.split()
    run = subprocess.run([sys.executable, "-m", "firesim", "run", "--seed", "5", "--json"], capture_output=True,
                         text=True, check=True)
    assert float(printed[0]) == json.loads(run.stdout)["value_remaining"]
    assert -8 <= float(printed[1]) <= 8
