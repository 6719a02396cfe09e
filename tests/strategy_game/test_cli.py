import json

import pytest

from strategy_game.cli import main


def test_bench_reports_games_per_second(capsys):
    assert main(["bench", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["games_per_s"] > 0 and result["expert_decision_ms"] > 0


def test_help():
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
