"""foos.load_agent, foos.tournament, foos.plan and foos.league against the foos command."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import foos
from conftest import FOOS_BIN, TINY_TRAIN, run_foos


def play_in_python(agent, n, episodes, seed, task, opponent):
    """foos play's loop through VectorEnv: every environment counts its first
    ceil(episodes / n) episodes."""
    env = foos.VectorEnv(n, task=task, role="striker", opponent=opponent, seed=seed,
                         config={"task": {"action_space": agent.action_space}})
    obs, _ = env.reset()
    quota = -(-episodes // n)
    counted = np.zeros(n, dtype=np.int64)
    goals = behind = steps_sum = 0
    ret = 0.0
    while (counted < quota).any():
        obs, rew, term, trunc, infos = env.step(agent.act(obs))
        done = infos["_final_obs"] & (counted < quota)
        counted += done
        goals += int(((infos["events"] & foos.EVENT_GOAL) != 0)[done].sum())
        behind += int(((infos["events"] & foos.EVENT_BEHIND_STRIKER) != 0)[done].sum())
        steps_sum += int(infos["episode"]["l"][done].sum())
        ret += float(infos["episode"]["r"][done].astype(np.float64).sum())
    return int(counted.sum()), goals, behind, steps_sum, ret


@pytest.mark.parametrize("name,task,opponent", [
    ("striker", "striker", "tracker"),
    ("striker_continuous", "striker", "none"),
    ("game_striker", "game", "tracker"),
    ("game_striker", "game", "goalkeeper"),  # a frozen goalkeeper checkpoint as the opponent
])
def test_a_loaded_agent_plays_as_foos_play(checkpoints, tmp_path, name, task, opponent):
    path = checkpoints[name]
    if opponent in checkpoints:
        opponent = str(checkpoints[opponent])
    agent = foos.load_agent(path)
    assert agent.role == "striker"
    assert agent.action_space == ("continuous" if name.endswith("continuous") else "multi_discrete")
    (tmp_path / "table.json").write_text("{}")
    r = run_foos("play", "--striker", path, "--goalkeeper", opponent, "--task", task,
                 "--envs", 24, "--episodes", 150, "--seed", 3, "--config", tmp_path / "table.json",
                 "--json")
    j = json.loads(r.stdout)
    ended, goals, behind, steps_sum, ret = play_in_python(agent, 24, 150, 3, task, opponent)
    assert ended == j["episodes"] == 24 * 7  # ceil(150 / 24) = 7 per environment
    assert goals == j["goals"]
    assert behind == j["behind_striker"]
    assert steps_sum / ended == pytest.approx(j["mean_episode_steps"], rel=1e-12)
    assert ret / ended == pytest.approx(j["mean_return"], abs=1e-5)


def test_agent_actions_are_batched_deterministic_and_checked(checkpoints):
    agent = foos.load_agent(checkpoints["striker"])
    env = foos.VectorEnv(50, task="striker", opponent="tracker", seed=8)
    obs, _ = env.reset()
    a = agent.act(obs)
    assert a.shape == (50, 2) and a.dtype == np.int32
    assert np.all((a >= 0) & (a < 11))
    # one batch or one row at a time: the same actions
    rows = np.concatenate([agent.act(obs[i:i + 1]) for i in range(50)])
    assert np.array_equal(a, rows)
    assert np.array_equal(agent.act(obs.astype(np.float64)), a)
    sampled = agent.act(obs, deterministic=False)
    assert sampled.shape == (50, 2)
    # sampling draws from the agent's own stream: the same seed gives the same samples
    again = foos.load_agent(checkpoints["striker"]).act(obs, deterministic=False)
    assert np.array_equal(sampled, again)
    other = foos.load_agent(checkpoints["striker"], seed=9).act(obs, deterministic=False)
    assert not np.array_equal(sampled, other)
    with pytest.raises(ValueError, match=r"shape \(n, %d\)" % agent.obs_dim):
        agent.act(obs[:, :-1])
    bad = obs.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="observation 3 value 2 is nan"):
        agent.act(bad)


def test_tournament_gives_the_commands_matrix(checkpoints):
    strikers = [str(checkpoints["game_striker"]), "tracker"]
    goalkeepers = [str(checkpoints["goalkeeper"]), "idle", "tracker"]
    r = foos.tournament(strikers, goalkeepers, episodes=20, seed=4)
    c = json.loads(run_foos("tournament", "--strikers", *strikers, "--goalkeepers", *goalkeepers,
                            "--episodes", 20, "--seed", 4, "--json").stdout)
    assert len(r["pairs"]) == len(c["pairs"]) == 6
    for p, q in zip(r["pairs"], c["pairs"]):
        assert p == q
    assert r["goal_rate"].shape == (2, 3)
    for i in range(2):
        for k in range(3):
            q = c["pairs"][i * 3 + k]
            assert r["goal_rate"][i, k] == q["goal_rate"]
            assert r["event_return"][i, k] == q["event_return"]
            assert r["mean_return"][i, k] == q["mean_return"]
    assert r["episodes_per_pair"] == c["episodes_per_pair"] == 20
    styled = foos.tournament(strikers, goalkeepers, episodes=20, seed=4, play_style=True)
    c = json.loads(run_foos("tournament", "--strikers", *strikers, "--goalkeepers", *goalkeepers,
                            "--episodes", 20, "--seed", 4, "--json", "--play-style").stdout)
    for p, q in zip(styled["pairs"], c["pairs"]):
        assert p["play_style"] == q["play_style"]
        assert p["play_style"]["striker_spawns"]["episodes"] == 10
    assert "play_style" not in r["pairs"][0]


def test_plan_gives_the_commands_summary_and_demonstrations(tmp_path):
    args = dict(spawns=3, seed=2, population=256, horizon=20, iterations=3)
    summary, demos = foos.plan(opponent="idle", return_demos=True, demos=tmp_path / "d.demos",
                               **args)
    run_foos("plan", "--opponent", "idle", "--spawns", 3, "--seed", 2, "--population", 256,
             "--horizon", 20, "--iterations", 3, "--quiet", "--json", tmp_path / "c.json")
    c = json.loads((tmp_path / "c.json").read_text())
    for key in ("all", "classes", "spawns", "opponent", "population", "horizon"):
        assert summary[key] == c[key], key
    solved = summary["all"]["solved"]
    assert solved > 0
    assert len(demos["episode_lengths"]) == solved - demos["not_reproduced"]
    steps = int(demos["episode_lengths"].sum())
    assert demos["obs"].shape[0] == steps == demos["actions"].shape[0] == demos["rewards"].shape[0]
    assert np.all(demos["episode_events"] & foos.EVENT_GOAL)
    assert (tmp_path / "d.demos").stat().st_size > 0
    # simplified, the same plans hold the rod still (the centre bin) far more often
    _, simple = foos.plan(opponent="idle", return_demos=True, simplify=True, **args)
    assert len(simple["episode_lengths"]) > 0
    assert np.all(simple["episode_events"] & foos.EVENT_GOAL)
    assert (simple["actions"] == 5).mean() > (demos["actions"] == 5).mean() + 0.2
    with pytest.raises(ValueError, match="opponent random"):
        foos.plan(opponent="random", **args)
    with pytest.raises(foos.ConfigError, match="learning_rat"):
        foos.plan(config={"learning_rat": 1}, **args)


def test_plan_from_a_prior_agent_corrects_its_own_play(checkpoints):
    args = dict(spawns=3, seed=2, population=256, horizon=20, iterations=3)
    s = foos.plan(opponent="idle", prior=checkpoints["striker"], **args)
    p = s["prior"]
    assert p["agent"] == str(checkpoints["striker"])
    # None keeps foos plan's defaults; given, they reach the search
    assert (p["prior_probability"], p["change_cost"]) == (0.9, 0.05)
    q = foos.plan(opponent="idle", prior=checkpoints["striker"], prior_probability=0.5,
                  change_cost=0.2, **args)["prior"]
    assert (q["prior_probability"], q["change_cost"]) == (0.5, 0.2)
    assert p["not_reproduced"] == 0  # the idle keeper is deterministic: the play replays
    assert 0 <= p["scored"] <= 3
    assert p["kept"] <= p["scored"]  # only a prior that scores can be kept unchanged
    # a spawn whose prior did not score needs a change to be solved
    for sp in s["spawns"]:
        if sp["solved"] and not sp["prior_scored"]:
            assert sp["changes"] > 0
    with pytest.raises(ValueError, match="prior"):
        foos.plan(opponent="idle", prior=checkpoints["striker"], ball=[0.3395, 0.0175, 0.05, 0, 0, 0])
    with pytest.raises(ValueError, match="prior"):
        foos.plan(opponent="idle", prior="no/such.ckpt", **args)


TINY_LEAGUE = {"ensemble": 2, "iterations": 1, "rollouts_per_iteration": 2, "warm_start": False,
               "episodes_per_pair": 4, "cross_episodes_per_pair": 2, "train": TINY_TRAIN}


def test_league_runs_into_a_folder_and_refuses_a_bad_config(tmp_path):
    r = foos.league(tmp_path / "lg", config=TINY_LEAGUE, seed=3, quiet=True, report=False)
    assert r["stopped"] is False and r["samples"] > 0
    assert (tmp_path / "lg" / "cross" / "ratings.json").exists()
    assert (tmp_path / "lg" / "final" / "matrix.json").exists()
    # a finished league resumes to nothing new
    again = foos.league(tmp_path / "lg", resume=True, quiet=True, report=False)
    assert again["samples"] == 0
    with pytest.raises(foos.ConfigError, match="unknown key 'ensembel'"):
        foos.league(tmp_path / "bad", config={"ensembel": 2})
    with pytest.raises(ValueError, match="preset, config and seed cannot change"):
        foos.league(tmp_path / "lg", resume=True, seed=4)
    with pytest.raises(ValueError, match="preset, config and seed cannot change"):
        foos.league(tmp_path / "lg", resume=True, preset="fast")


def test_ctrl_c_stops_a_league_after_a_phase_and_it_resumes(tmp_path):
    # long enough (several seconds) for Ctrl-C to land in a training phase
    cfg = dict(TINY_LEAGUE, iterations=4, rollouts_per_iteration=40,
               train=dict(TINY_TRAIN, num_envs=32, n_steps_per_env=64, minibatch_size=512))
    script = (
        "import foos, sys, json\n"
        f"cfg = json.loads({json.dumps(json.dumps(cfg))})\n"
        "try:\n"
        f"    foos.league({str(tmp_path / 'lg')!r}, config=cfg, seed=1, report=False)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt as e:\n"
        "    print('interrupted:', e)\n"
        # Python's own Ctrl-C handling is back: a SIGINT raises KeyboardInterrupt again
        "import os, signal, time\n"
        "try:\n"
        "    os.kill(os.getpid(), signal.SIGINT)\n"
        "    time.sleep(5)\n"
        "except KeyboardInterrupt:\n"
        "    print('handler restored')\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    # wait for the first training phase to start, then press Ctrl-C
    deadline = time.time() + 60
    while time.time() < deadline and not (tmp_path / "lg" / "league.league").exists():
        time.sleep(0.05)
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert "finished" not in out, "the league finished before Ctrl-C arrived: make it longer"
    assert "interrupted:" in out and "resume=True" in out, (out, err)
    assert "handler restored" in out, (out, err)
    assert not list((tmp_path / "lg").rglob("*.tmp*"))  # nothing half-written
    r = foos.league(tmp_path / "lg", resume=True, quiet=True, report=False)
    assert r["stopped"] is False
    assert (tmp_path / "lg" / "cross" / "ratings.json").exists()


def test_errors_are_python_exceptions_with_the_commands_messages(checkpoints, tmp_path):
    with pytest.raises(foos.ConfigError, match="unknown key 'materals'"):
        foos.VectorEnv(4, config={"materals": {"field_friction": 0.1}})
    with pytest.raises(foos.ConfigError, match="field_friction"):
        foos.VectorEnv(4, config={"materials": {"field_friction": -1}})
    with pytest.raises(ValueError, match="opponent=\"none\""):
        foos.VectorEnv(4, task="game", opponent="none")
    with pytest.raises(ValueError, match="trackr"):
        foos.VectorEnv(4, opponent="tracker+trackr")
    env = foos.VectorEnv(4, opponent="tracker")
    env.reset()
    with pytest.raises(ValueError, match=r"expected shape \(4, 2\).*got \(3, 2\)"):
        env.step(np.zeros((3, 2), dtype=np.int32))
    with pytest.raises(TypeError, match="integer array"):
        env.step(np.zeros((4, 2), dtype=np.float32))
    with pytest.raises(TypeError, match="bool"):
        env.step(np.zeros((4, 2), dtype=bool))
    with pytest.raises(ValueError, match="environment 2, axis 1.*bin 11 outside"):
        env.step(np.array([[0, 0], [0, 0], [0, 11], [0, 0]]))
    with pytest.raises(ValueError, match="environment 1, axis 0.*bin 1099511627776 outside"):
        env.step(np.array([[0, 0], [2**40, 0], [0, 0], [0, 0]]))  # not wrapped into a bin
    with pytest.raises(ValueError, match="bin -3 outside"):
        env.step(np.array([[0, 0], [-3, 0], [0, 0], [0, 0]]))
    with pytest.raises(TypeError, match="complex"):
        env.step(np.zeros((4, 2), dtype=np.complex64))
    with pytest.raises(ValueError, match=r"expected shape \(4, 2\).*got \(\)"):
        env.step(object())
    with pytest.raises(ValueError, match='role="goalkeeper".*task="game"'):
        foos.VectorEnv(4, role="goalkeeper")
    with pytest.raises(ValueError, match="strikers none"):
        foos.tournament(["none"], ["tracker"], episodes=2)
    with pytest.raises(foos.FileError, match="nothere.json"):
        foos.VectorEnv(4, config=str(tmp_path / "nothere.json"))
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"bal": [0] * 6})
    c = foos.VectorEnv(4, config={"task": {"action_space": "continuous"}})
    nan = np.zeros((4, 2))
    nan[1, 0] = np.nan
    with pytest.raises(ValueError, match="environment 1, axis 0 \\(lateral\\) is nan"):
        c.step(nan)
    inf = np.zeros((4, 2))
    inf[3, 1] = np.inf
    with pytest.raises(ValueError, match="environment 3, axis 1 \\(angular\\) is inf"):
        c.step(inf)
    c.step(np.zeros((4, 2), dtype=np.int64))  # integers are commands too
    # a damaged checkpoint: truncated, and a foreign file
    data = checkpoints["striker"].read_bytes()
    (tmp_path / "cut.ckpt").write_bytes(data[: len(data) // 2])
    with pytest.raises(foos.FileError, match="cut.ckpt"):
        foos.load_agent(tmp_path / "cut.ckpt")
    (tmp_path / "foreign.ckpt").write_text("not a checkpoint")
    with pytest.raises(foos.CheckpointError, match="foreign.ckpt"):
        foos.load_agent(tmp_path / "foreign.ckpt")
    with pytest.raises(ValueError, match="missing.ckpt: not a policy.*no such checkpoint file"):
        foos.VectorEnv(4, task="game", opponent=str(tmp_path / "missing.ckpt"))
    with pytest.raises(foos.FileError, match="missing.ckpt"):
        foos.load_agent(tmp_path / "missing.ckpt")
    # a goalkeeper checkpoint on the striker's rod (the goalkeeper's opponent) does not fit
    with pytest.raises(foos.FileError, match="goalkeeper"):
        foos.VectorEnv(4, task="game", role="goalkeeper", opponent=str(checkpoints["goalkeeper"]))
