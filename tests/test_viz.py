"""`scout-viz --save FILE.rrd` on a dataset episode and on a recorded rollout, read back with rerun's own reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun.dataframe as rrd

from lerobot_scout import viz
from lerobot_scout.converters.lerobot_writer import write_dataset
from lerobot_scout.synthetic import generate_episodes

NUM_POINTS = 32
ATTEMPTS = 4


def read_back(path: Path) -> dict[str, list]:
    """Column name -> values per attempt, from the saved recording."""
    table = rrd.load_recording(path).view(index="attempt", contents="/**").select().read_all()
    return {name: table.column(name).to_pylist() for name in table.schema.names}


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list]:
    episodes = generate_episodes(3, seed=0, num_points=NUM_POINTS, attempts=ATTEMPTS)
    root = write_dataset(episodes, tmp_path_factory.mktemp("viz") / "data", "local/data", NUM_POINTS, 3, progress=False)
    return root, episodes


def test_dataset_episode_holds_clouds_actions_and_scalars(dataset: tuple[Path, list], tmp_path: Path) -> None:
    root, episodes = dataset
    out = tmp_path / "episode.rrd"
    viz.main(["--root", str(root), "--episode", "1", "--save", str(out)])
    columns = read_back(out)
    episode = episodes[1]
    assert columns["attempt"] == list(range(ATTEMPTS))
    scenes = columns["/world/scene:Points3D:positions"]
    assert np.allclose(np.array(scenes[2]), episode.environment_state[2, 0])
    # The outcome of attempt t is the next frame's outcome slot; the last attempt has none in a dataset.
    outcomes = columns["/world/outcome:Points3D:positions"]
    assert np.allclose(np.array(outcomes[0]), episode.environment_state[1, 1]) and outcomes[-1] is None
    executed = columns["/world/action/executed/point:Points3D:positions"]
    assert np.allclose(np.array(executed[1])[0], episode.state[2, :3])
    expert = columns["/world/action/expert/point:Points3D:positions"]
    assert np.allclose(np.array(expert[3])[0], episode.action[3])
    assert [v[0] for v in columns["/attempt/success:Scalars:scalars"]] == [float(s) for s in episode.success]
    assert [v[0] for v in columns["/attempt/reward:Scalars:scalars"]] == pytest.approx(episode.reward.tolist())
    assert [v[0] for v in columns["/episode/hidden_param:Scalars:scalars"]] == pytest.approx(episode.hidden_param.tolist())


def test_recorded_rollout_shows_the_mixture_and_every_executed_action(tmp_path: Path) -> None:
    episode = generate_episodes(1, seed=3, num_points=NUM_POINTS, attempts=ATTEMPTS)[0]
    rng = np.random.default_rng(0)
    executed = rng.normal(size=(ATTEMPTS, 3)).astype(np.float32)
    means = rng.normal(size=(ATTEMPTS, 7, 3)).astype(np.float32)
    log_weights = np.log(rng.dirichlet(np.ones(7), size=ATTEMPTS)).astype(np.float32)
    path = tmp_path / "rollout.npz"
    np.savez(path, task=np.array(episode.task), executed_action=executed, mixture_means=means,
             mixture_log_weights=log_weights, **{k: getattr(episode, k) for k in
                                                 ("environment_state", "state", "action", "reward", "success",
                                                  "hidden_param")})
    viz.main(["--npz", str(path), "--save", str(tmp_path / "rollout.rrd")])
    columns = read_back(tmp_path / "rollout.rrd")
    assert np.allclose(np.array(columns["/world/policy/means:Points3D:positions"][2]), means[2])
    # A recording stores the last executed action, which a dataset cannot.
    assert np.allclose(np.array(columns["/world/action/executed/point:Points3D:positions"][-1])[0], executed[-1])


def test_bad_input_is_one_line_and_exit_2(dataset: tuple[Path, list], tmp_path: Path,
                                          capsys: pytest.CaptureFixture) -> None:
    root, _ = dataset
    for argv in (["--root", str(root), "--episode", "7", "--save", str(tmp_path / "x.rrd")],
                 ["--root", str(tmp_path), "--save", str(tmp_path / "x.rrd")],
                 ["--root", str(root), "--save", str(tmp_path / "x.png")]):
        with pytest.raises(SystemExit) as exit_info:
            viz.main(argv)
        stderr = capsys.readouterr().err
        assert exit_info.value.code == 2 and stderr.count("\n") == 1 and stderr.startswith("scout-viz: error:"), stderr
    assert not (tmp_path / "x.rrd").exists()
