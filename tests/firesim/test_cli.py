import json
import subprocess
import sys
from pathlib import Path

import pytest

from firesim.cli import main

BAD = Path(__file__).resolve().parents[3] / "shared" / "acceptance" / "bad"


def test_run_json_carries_the_promised_fields(capsys):
    assert main(["run", "--ticks", "50", "--seed", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert {"value_remaining", "policy", "seed", "ticks", "agents", "buildings"} <= set(result)
    assert result["ticks"] == 50 and result["policy"] == "default" and result["buildings"] == 18
    assert 0 <= result["value_remaining"] <= 1


def test_same_seed_gives_the_same_result_through_the_command_line(capsys):
    main(["run", "--ticks", "80", "--seed", "9", "--json"])
    first = json.loads(capsys.readouterr().out)
    main(["run", "--ticks", "80", "--seed", "9", "--json"])
    assert json.loads(capsys.readouterr().out) == first


def test_run_records(tmp_path, capsys):
    out = tmp_path / "sub" / "run.rrd"
    assert main(["run", "--ticks", "20", "--record", str(out)]) == 0
    assert out.exists() and out.stat().st_size > 1000
    assert "recording written" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["run", "--ticks", "-3"], ["run", "--agents", "0"], ["run", "--seed", "x"],
                                  ["run", "--record", "out.txt"], ["run", "--policy", "nonsense"],
                                  ["run", "--world", "/no/such/world.yaml"]])
def test_bad_options_exit_2_with_one_line(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        code = main(argv)
        raise SystemExit(code)
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]


@pytest.mark.skipif(not BAD.exists(), reason="shared bad inputs not present")
def test_bad_world_file_through_the_console_script():
    bad = BAD / "world_truncated.yaml"
    proc = subprocess.run([sys.executable, "-m", "firesim", "run", "--world", str(bad), "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stdout == ""
    assert "world_truncated.yaml" in proc.stderr and "Traceback" not in proc.stderr


def test_help_everywhere():
    for argv in (["--help"], ["run", "--help"], ["bench", "--help"]):
        with pytest.raises(SystemExit) as stop:
            main(argv)
        assert stop.value.code == 0
