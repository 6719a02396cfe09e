import json
import subprocess
import sys
from pathlib import Path

import pytest

from firesim.cli.main import main

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"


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


def test_train_writes_a_policy_that_run_uses(tmp_path, capsys):
    policy = tmp_path / "learned.yaml"
    assert main(["train", "--out", str(policy), "--json", "--iterations", "200"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["iterations"] == 200 and result["train_agreement"] >= 0.8
    assert set(result["weights"]) >= {"fire", "size", "health", "closest_task", "closest_agent", "blurred_size",
                                      "blurred_health", "constant"}
    assert main(["run", "--policy", str(policy), "--ticks", "60", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["policy"] == "learned"


def timeline_values(path, entity_suffix, timeline):
    from rerun.chunk import RrdReader

    values = set()
    for chunk in RrdReader(str(path)).stream():
        if str(chunk.entity_path).endswith(entity_suffix) and not chunk.is_static:
            batch = chunk.to_record_batch()
            if timeline in batch.schema.names:
                values.update(v for v in batch.column(timeline).to_pylist() if v is not None)
    return values


def test_train_records_its_curves(tmp_path, capsys):
    rrd = tmp_path / "training.rrd"
    assert main(["train", "--out", str(tmp_path / "p.yaml"), "--iterations", "50", "--record", str(rrd)]) == 0
    for name in ("training/objective", "training/agreement"):
        assert timeline_values(rrd, name, "iteration") == set(range(1, 51))  # one point per iteration


def test_expert_policy_runs(capsys):
    assert main(["run", "--policy", "expert", "--ticks", "40", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["policy"] == "expert"


def test_demos_expert_then_show(tmp_path, capsys):
    demos, rrd = tmp_path / "expert.yaml", tmp_path / "demos.rrd"
    assert main(["demos", "expert", "--count", "2", "--seed", "4", "--out", str(demos), "--ticks", "200"]) == 0
    assert main(["demos", "show", str(demos), "--record", str(rrd)]) == 0
    from firesim.learning.demos import load_demos

    assert len(load_demos(demos).demonstrations) == 2
    assert timeline_values(rrd, "demos/world/buildings", "scene") == {0, 1}  # one step per demonstration


@pytest.mark.parametrize("name", ["firedemos_empty.yaml", "firedemos_truncated.yaml", "firedemos_wrong_domain.yaml"])
def test_train_refuses_bad_demonstrations_and_writes_nothing(tmp_path, capsys, name):
    out = tmp_path / "p.yaml"
    assert main(["train", "--demos", str(BAD / name), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0] and not out.exists()


@pytest.mark.parametrize("name", ["firepolicy_length.yaml", "firepolicy_nan.yaml", "firepolicy_wrong_domain.yaml"])
def test_run_refuses_bad_policies(capsys, name):
    assert main(["run", "--policy", str(BAD / name), "--ticks", "5", "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and name in captured.err


def test_compare_json_summary_and_recorded_trial(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", "--policy", "expert", "--trials", "2", "--ticks", "40", "--workers", "1",
                 "--record-trials", "1", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["trials"] == 2 and summary["policy"] == "expert" and summary["baseline"] == "default"
    assert (out / "trial_000.rrd").exists() and not (out / "trial_001.rrd").exists()
    for run in ("expert", "default"):  # both runs of the trial, side by side in one recording, every tick
        assert len(timeline_values(out / "trial_000.rrd", f"{run}/world/agents", "tick")) == 41


@pytest.mark.parametrize("argv", [["compare", "--policy", "default", "--trials", "0", "--out", "x"],
                                  ["compare", "--policy", "nope.yaml", "--out", "x"],
                                  ["compare", "--policy", "default", "--scheduler", "tcp://1.2.3.4:1", "--out", "x"]])
def test_compare_refuses_bad_options(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        raise SystemExit(main(argv))
    assert stop.value.code == 2 and not (tmp_path / "x").exists()


def test_the_command_lines_parse_without_loading_the_simulation():
    """--help and a bad option answer at once: building either parser imports no compiled or
    scientific library (they cost about two seconds to load)."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from firesim.cli.main import build_parser; build_parser()\n"
            "from strategy_game.cli.main import build_parser as game_parser; game_parser()\n"
            "heavy = ('numba', 'scipy', 'pymunk', 'shapely', 'matplotlib', 'rerun', 'torch', 'market')\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & set(heavy)))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
