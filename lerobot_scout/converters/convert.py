"""Recordings in the plain rollout format (a folder of `.npz` files, one episode each) -> a LeRobotDataset.

The format is specified in `lerobot_scout.converters.rollout_format` (module docstring): per episode of T >= 2
attempts with N points and A = 3 or 6 action dims, the float32 arrays `environment_state` (T, 2, N, 3),
`state` (T, A+1), `action` (T, A) (the expert label), `reward` (T,), `hidden_param` (T,), the bool array
`success` (T,) and a 0-d string `task`, all following docs/interaction_contract.md. Save one with
`Episode.save_npz(path)` or `np.savez(path, task=np.array("..."), environment_state=..., ...)`.

Every file is read and validated before anything is created, so a bad recording leaves no output folder, and
the error names the file, the key and the problem. All episodes must agree on N and A.

Usage: scout-convert --input DIR_OF_NPZ --root OUT [--repo-id local/x] [--fps 4]

Errors and interrupts: docs/hardening.md.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from lerobot_scout.converters.cli import OneLineArgumentParser, run_cli
from lerobot_scout.converters.lerobot_writer import DEFAULT_FPS, check_new_root, validate_fps, write_dataset
from lerobot_scout.converters.rollout_format import Episode, InputError, RolloutFormatError, load_npz
from lerobot_scout.hub import CheckpointError, check_hub_dataset_id, push_dataset


def validate_recordings(input_dir: Path) -> tuple[list[Path], int, int]:
    """Load and validate every `*.npz` in `input_dir` (sorted by name); returns (files, N, A)."""
    input_dir = Path(input_dir)
    if input_dir.is_file():
        raise InputError(f"input {input_dir} is a file; --input takes the folder that holds the *.npz episodes "
                         f"(here perhaps {input_dir.parent})")
    if not input_dir.is_dir():
        raise InputError(f"input folder {input_dir} does not exist")
    files = sorted(input_dir.glob("*.npz"))
    if not files:
        raise RolloutFormatError(f"{input_dir}: no *.npz episode files")
    shape: tuple[int, int] | None = None
    first = files[0]
    for path in files:
        episode = load_npz(path)
        episode_shape = (episode.environment_state.shape[2], episode.action.shape[1])
        if shape is None:
            shape = episode_shape
        elif episode_shape != shape:
            raise RolloutFormatError(
                f"{path}: key 'environment_state'/'action': N={episode_shape[0]}, A={episode_shape[1]} differ "
                f"from N={shape[0]}, A={shape[1]} of {first}; all episodes of a dataset must agree")
    return files, *shape


def convert(input_dir: Path, root: Path, repo_id: str | None = None, fps: int = DEFAULT_FPS,
            progress: bool = True) -> Path:
    """Validate every recording in `input_dir`, then write them (in file-name order) as a dataset at `root`."""
    root = check_new_root(root)  # argument errors first, before reading every recording
    fps = validate_fps(fps)
    files, num_points, action_dim = validate_recordings(input_dir)

    def episodes() -> Iterator[Episode]:  # a second read keeps only one episode in memory at a time
        for path in files:
            yield load_npz(path)

    return write_dataset(episodes(), root, repo_id or f"local/{root.name}", num_points, action_dim, fps=fps,
                         total=len(files), progress=progress)


def main() -> None:
    parser = OneLineArgumentParser(prog="scout-convert",
                                   description="Convert rollout-format .npz episodes to a LeRobotDataset.")
    parser.add_argument("--input", required=True, type=Path, help="folder of *.npz episode files")
    parser.add_argument("--root", required=True, type=Path, help="output dataset folder (must not exist)")
    parser.add_argument("--repo-id", default=None, help="dataset repo id (default: local/<root name>)")
    parser.add_argument("--fps", type=int, default=DEFAULT_FPS, help="frames (attempts) per second")
    parser.add_argument("--push-to-hub", action="store_true",
                        help="upload the dataset as --repo-id (USER/NAME) with a card that documents the contract")
    args = parser.parse_args()

    def body() -> None:
        if args.push_to_hub:
            check_hub_dataset_id(args.repo_id)
        root = convert(args.input, args.root, args.repo_id, args.fps)
        print(f"wrote the episodes of {args.input} to {root}")
        if args.push_to_hub:
            push_dataset(root, args.repo_id)
            print(f"pushed {root} to https://huggingface.co/datasets/{args.repo_id}")

    run_cli("scout-convert", body, user_errors=(CheckpointError,))


if __name__ == "__main__":
    main()
