"""scripts/crossplay end to end on a tiny league: the agents trained alone, the cross-play
tournament and the exploitability search, at tiny sizes."""

import json
import os
import subprocess
import sys

from conftest import FOOS_BIN, TINY_TRAIN, run_foos

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "crossplay")
TINY = ["--samples", "16384", "--spawns", "4", "--demos-per-spawn", "2", "--exploit-spawns",
        "4", "--episodes", "20", "--threads", "1"]


def crossplay(out, *leagues, args=TINY):
    env = dict(os.environ, FOOS=os.path.abspath(FOOS_BIN))
    return subprocess.run([sys.executable, SCRIPT, *map(str, args), str(out), *map(str, leagues)],
                          capture_output=True, text=True, env=env)


def test_crossplay_measures_a_league_against_agents_trained_alone(tmp_path):
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps({
        "ensemble": 2, "iterations": 2, "rollouts_per_iteration": 2, "warm_start_rollouts": 1,
        "warm_start_spawns": 2, "warm_start_demos_per_spawn": 2, "episodes_per_pair": 8,
        "cross_episodes_per_pair": 4, "train": dict(TINY_TRAIN)}))
    league = tmp_path / "league-s4"
    run_foos("league", "--config", cfg, "--seed", 4, "--no-report", "--out", league)

    out = tmp_path / "xp"
    r = crossplay(out, league)
    assert r.returncode == 0, r.stdout + r.stderr
    # the league's seed 4: the striker of seed 6, the keeper of seed 5
    assert "training the striker alone, seed 6" in r.stdout
    assert "training the goalkeeper alone, seed 5" in r.stdout
    rows = json.load(open(out / "crossplay.json"))
    assert len(rows) == 1
    row = rows[0]
    assert row["seed"] == 4 and row["iterations"] == 2
    for k in ("league_strikers_vs_goalkeeper_alone", "striker_alone_vs_goalkeeper_alone",
              "striker_alone_vs_league_goalkeepers", "league_strikers_vs_league_goalkeepers",
              "tracker_vs_league_goalkeepers", "tracker_vs_goalkeeper_alone"):
        assert 0.0 <= row[k] <= 100.0, k
    # the tournament's own numbers: the league strikers against the keeper trained alone
    t = json.load(open(out / "tournament-league-s4.json"))
    g = row["goalkeeper_alone"]
    rates = [p["goal_rate"] for p in t["pairs"]
             if p["goalkeeper"] == g and "/iter-2/strikers/" in p["striker"]]
    assert len(rates) == 2
    assert abs(row["league_strikers_vs_goalkeeper_alone"] - 50.0 * sum(rates)) < 1e-9
    # the game's rules of the league, on the striker's spawns
    game = json.load(open(league / "config.json"))["game"]
    spawns = json.load(open(out / "game-striker.json"))
    assert spawns["episode"]["game_spawns"] == "striker"
    assert json.load(open(out / "game.json")) == game
    # exploitability: both keepers of iterations 1 and 2, out of the spawns searched
    for it in ("1", "2"):
        assert len(row["exploitability"][it]) == 2
        for k in row["exploitability"][it]:
            assert k["of"] == 4 and 0 <= k["solved"] <= 4
    assert "| league |" in r.stdout

    # a second call reuses the agents trained alone: nothing is trained again, same numbers
    r2 = crossplay(out, league)
    assert r2.returncode == 0, r2.stdout + r2.stderr
    assert "training" not in r2.stdout
    assert json.load(open(out / "crossplay.json")) == rows

    # other settings in the same folder are refused, naming the setting and the fix
    r3 = crossplay(out, league, args=[a if a != "16384" else "32768" for a in TINY])
    assert r3.returncode != 0
    assert "samples" in r3.stderr and "another OUT folder" in r3.stderr


def test_crossplay_refuses_a_folder_that_is_not_a_finished_league(tmp_path):
    r = crossplay(tmp_path / "xp", tmp_path)
    assert r.returncode != 0
    assert "no config.json: not a foos league folder" in r.stderr
