"""Agents, the tournament, the search and the league from Python (docs/python.md)."""

import json
import os

import numpy as np

from . import _core
from .envs import config_json


class Agent:
    """A trained agent from its checkpoint, played frozen as ``foos play`` plays it: its
    observation normaliser never updates. ``act(obs)`` takes a batch of raw observations
    (n, obs_dim), as the environments return them, and returns the actions (n, 2): int32 bins
    (multi_discrete) or float32 commands in [-1, 1] (continuous), the most likely action when
    ``deterministic``, else a sample from the agent's own random stream (``seed``)."""

    def __init__(self, path, seed=0):
        self._a = _core._Agent(os.fspath(path), int(seed))
        self.path = self._a.path
        self.role = self._a.role
        self.channels = list(self._a.channels)
        self.obs_dim = self._a.obs_dim
        self.action_space = self._a.action_space
        self.action_nvec = list(self._a.action_nvec)
        self.samples = self._a.samples

    def act(self, obs, deterministic=True):
        return self._a.act(obs, bool(deterministic))

    def __call__(self, obs, deterministic=True):
        return self.act(obs, deterministic)

    def __repr__(self):
        return f"foos.Agent({self.path!r}, role={self.role!r}, {self.action_space})"


def load_agent(path, seed=0):
    """The agent of a checkpoint file (``foos train`` or a league's ``iter-K/...ckpt``).
    Raises foos.FileError naming the file for a missing, truncated or foreign one."""
    return Agent(path, seed)


# the per-pair values of foos tournament --json that tournament() also gives as matrices
_MATRICES = ("goal_rate", "mean_return", "event_return", "behind_striker_rate",
             "striker_foul_rate", "goalkeeper_foul_rate", "mean_episode_steps", "episodes")


def _names(players, what):
    if isinstance(players, (str, os.PathLike)):
        players = [players]
    names = [os.fspath(p) if isinstance(p, os.PathLike) else p for p in players]
    for n in names:
        if not isinstance(n, str):
            raise TypeError(f"{what}: expected names or checkpoint paths, got {type(n).__name__}")
    return names


def tournament(strikers, goalkeepers, episodes=100, seed=1, threads=0, config=None,
               play_style=False):
    """Every striker against every goalkeeper in one batched sweep of the game, as
    ``foos tournament --json``. Players are named as on the command line (idle, random,
    tracker, a mixture, or a checkpoint path, played deterministically).

    Returns a dict: "strikers", "goalkeepers", "episodes_per_pair", "seconds", "pairs" (the
    command's per-pair objects, row-major) and one (strikers, goalkeepers) NumPy matrix per
    value: goal_rate, mean_return (the striker's, shaping included), event_return (the
    events' alone), behind_striker_rate, striker_foul_rate, goalkeeper_foul_rate,
    mean_episode_steps and episodes. With ``play_style`` every pair also has "play_style",
    the agents' play per spawn class as ``foos tournament --play-style`` counts it (shots,
    time to the first shot, blocks, the keeper on the line; docs/league.md)."""
    s, g = _names(strikers, "strikers"), _names(goalkeepers, "goalkeepers")
    text, source = config_json(config)
    out = json.loads(_core._tournament(s, g, int(episodes), int(seed), int(threads), text, source,
                                       bool(play_style)))
    for key in _MATRICES:
        out[key] = np.array([p[key] for p in out["pairs"]], dtype=np.float64).reshape(len(s), len(g))
    return out


def plan(opponent=None, spawns=300, seed=1, preset="throughput", config=None,
         action_space=None, population=4096, horizon=30, iterations=8, demos_per_spawn=1,
         simplify=False, threads=0, ball=None, demos=None, return_demos=False, quiet=True,
         prior=None, prior_probability=None, change_cost=None):
    """The open-loop search of ``foos plan``: the cross-entropy method over the striker's action
    sequences from ``spawns`` training spawns (or one ``ball`` state [x, y, z, vx, vy, vz])
    against ``opponent`` (none, idle, tracker or a goalkeeper checkpoint; None: the training
    config's, the empty goal by default). ``config`` is a training config (docs/training.md)
    over ``preset``. ``simplify`` reduces every kept scoring sequence to the actions its goal
    needs, the others holding the rod still (``foos plan --simplify``). ``prior`` (a striker
    checkpoint) searches for the smallest change to that agent's own deterministic play that
    scores (``foos plan --prior``; ``prior_probability`` and ``change_cost`` as there, None:
    its defaults): the summary's "prior" then says how often it scored by itself, how often
    its play was kept and changed and by how many entries on average, and each spawn's
    "changes".

    Returns the summary ``foos plan --json`` writes (a dict: "all" and "classes" with the
    solved fraction and steps to goal, and every spawn), or (summary, demonstrations) with
    ``return_demos``: a dict of arrays, "obs" (steps, obs_dim), "actions" (steps, 2),
    "rewards", "episode_lengths" and "episode_events", the solved spawns' episodes one after
    another, with "channels", "action_space", "opponent" and "not_reproduced" (solved plans
    that did not replay to their goal and were left out). ``demos`` also writes them to that file for ``foos train --pretrain``. Progress
    goes to stderr unless ``quiet``."""
    text, source = config_json(config)
    summary, d = _core._plan(preset, text, source, opponent or "", action_space or "", int(spawns),
                             int(seed), int(population), int(horizon), int(iterations),
                             int(demos_per_spawn), bool(simplify), int(threads),
                             None if ball is None else [float(v) for v in ball],
                             "" if demos is None else os.fspath(demos), bool(return_demos),
                             bool(quiet), "" if prior is None else os.fspath(prior),
                             None if prior_probability is None else float(prior_probability),
                             None if change_cost is None else float(change_cost))
    summary = json.loads(summary)
    return (summary, d) if return_demos else summary


def league(out, preset=None, config=None, seed=None, threads=None, resume=False, quiet=False,
           report=True):
    """Runs the league into the folder ``out`` (new or empty), as ``foos league --out``, with its
    progress line on stderr; ``resume=True`` continues the league there from its last
    completed phase (its config.json wins: preset, config and seed cannot be given then).
    ``config`` holds league keys (docs/league.md) over ``preset`` (quick, the default, fast or
    paper).

    Ctrl-C stops after the current phase, as the command does: the folder then holds the last
    completed phase, and KeyboardInterrupt is raised (``league(out, resume=True)``
    continues). Returns the run's timing (total_s, sweep_s, sim_s, inference_s, update_s,
    samples), "stopped" (False), and "report": the path of report.html, or None when
    ``report`` is False or it could not be written ("report_error" says why)."""
    text, source = config_json(config)
    r = _core._league(os.fspath(out), bool(resume), preset or "", text, source,
                      None if seed is None else int(seed),
                      None if threads is None else int(threads), bool(quiet), bool(report))
    if r["stopped"]:
        raise KeyboardInterrupt(
            f"foos.league: stopped by Ctrl-C; the last completed phase is saved in {out}, "
            f"foos.league({os.fspath(out)!r}, resume=True) continues")
    return r
