"""Every public input of the policies validated where it enters, for SCOUT and each baseline: one
`PolicyInputError` naming the key, what was expected and what came; float configs checked field by field; and
never a non-finite action."""

from __future__ import annotations

import pytest
import torch
from lerobot.configs.policies import PreTrainedConfig

from lerobot_scout.policies.common import NonFiniteActionError, PolicyInputError

from conftest import SMALL_POINTS, contract_features, episode_frames, synthetic_batch
from test_baselines import ALL_TYPES, trained_looking

ENV, STATE = "observation.environment_state", "observation.state"


def frame_with(**changes) -> dict:
    frame = episode_frames(0, attempts=2, num_envs=2)[1]
    frame.update(changes)
    return frame


def bad_state_flag(value: float) -> torch.Tensor:
    state = frame_with()[STATE].clone()
    state[0, -1] = value
    return state


def big_coordinate(value: float) -> torch.Tensor:
    env = frame_with()[ENV].clone()
    env[1, 1, 7, 2] = value
    return env


SELECT_CASES = {
    "missing env": ({ENV: None}, ENV, "has no 'observation.environment_state'"),
    "int env": ({ENV: torch.zeros(2, 2, SMALL_POINTS, 3, dtype=torch.int64)}, ENV, "got dtype torch.int64"),
    "bool state": ({STATE: torch.zeros(2, 4, dtype=torch.bool)}, STATE, "got dtype torch.bool"),
    "numpy state": ({STATE: frame_with()[STATE].numpy()}, STATE, "must be a torch.Tensor"),
    "batch mismatch": ({STATE: torch.zeros(3, 4)}, STATE, "batch of 3 but 'observation.environment_state' of 2"),
    "state rank": ({STATE: torch.zeros(2, 5, 4)}, STATE, r"must have shape \(B, 4\).*got \(2, 5, 4\)"),
    "env points": ({ENV: torch.zeros(2, 2, SMALL_POINTS + 1, 3)}, ENV, "must have shape"),
    "env rank": ({ENV: torch.zeros(2, 1, 2, SMALL_POINTS, 3)}, ENV, "must have shape"),
    "batch 0": ({ENV: torch.zeros(0, 2, SMALL_POINTS, 3), STATE: torch.zeros(0, 4)}, ENV, "batch of 0"),
    "flag 2": ({STATE: bad_state_flag(2.0)}, STATE, r"exactly 0.0 or 1.0; got \[2.0\]"),
    "flag -1": ({STATE: bad_state_flag(-1.0)}, STATE, "exactly 0.0 or 1.0"),
    "flag 0.4": ({STATE: bad_state_flag(0.4)}, STATE, "exactly 0.0 or 1.0"),
    "coordinate 1e20": ({ENV: big_coordinate(1e20)}, ENV, r"\|x\| <= 1000 m"),
    "coordinate nan": ({ENV: big_coordinate(float("nan"))}, ENV, "NaN or inf"),
    "previous action inf": ({STATE: frame_with()[STATE].index_fill(1, torch.tensor([0]), float("inf"))}, STATE,
                            "NaN or inf"),
}


@pytest.mark.parametrize("policy_type", ALL_TYPES)
@pytest.mark.parametrize("case", sorted(SELECT_CASES))
def test_select_action_refuses_bad_inputs_naming_the_key(policy_type: str, case: str) -> None:
    changes, key, message = SELECT_CASES[case]
    frame = frame_with(**changes)
    frame = {k: v for k, v in frame.items() if v is not None}
    policy = trained_looking(policy_type)
    with pytest.raises(PolicyInputError, match=message) as error:
        with torch.inference_mode():
            policy.select_action(frame)
    assert f"'{key}'" in str(error.value)


@pytest.mark.parametrize("policy_type", ALL_TYPES)
def test_float64_and_unbatched_inputs_are_cast_and_batched(policy_type: str) -> None:
    """Float64 (numpy's default) is cast to float32, documented in policies/common.py; one robot may be unbatched."""
    frames = episode_frames(0, attempts=3)
    reference_policy, policy = trained_looking(policy_type), trained_looking(policy_type)
    torch.manual_seed(0)
    with torch.inference_mode():
        reference = torch.stack([reference_policy.select_action(f) for f in frames])
    torch.manual_seed(0)
    with torch.inference_mode():
        cast = torch.stack([policy.select_action({k: v[0].double() for k, v in f.items()}) for f in frames])
    assert cast.dtype == torch.float32 and torch.equal(cast, reference)


TRAIN_CASES = {
    "missing action": (lambda b: b.pop("action"), "action", "has no 'action'"),
    "6-D action on a 3-D policy": (lambda b: b.update(action=torch.zeros(2, 6)), "action",
                                   r"must have shape \(2, 3\).*got \(2, 6\)"),
    "no time dimension": (lambda b: b.update({ENV: b[ENV][:, -1], STATE: b[STATE][:, -1]}), ENV,
                          r"must have shape \(B, T<=5, 2, 96, 3\)"),
    "T = 1": (lambda b: b.update({ENV: b[ENV][:, -1:], STATE: b[STATE][:, -1:]}), ENV, "T=1 frame"),
    "state T differs": (lambda b: b.update({STATE: b[STATE][:, 1:]}), STATE, r"must have shape \(2, 5, 4\)"),
    "pad mask shape": (lambda b: b.update({f"{ENV}_is_pad": torch.zeros(2, 3, dtype=torch.bool)}), f"{ENV}_is_pad",
                       r"shape \(2, 5\)"),
    "flag 0.4": (lambda b: b[STATE].__setitem__((0, 2, 3), 0.4), STATE, "exactly 0.0 or 1.0"),
    "int action": (lambda b: b.update(action=torch.zeros(2, 3, dtype=torch.int32)), "action", "torch.int32"),
    "huge label": (lambda b: b["action"].__setitem__((0, 0), 5e3), "action", r"\|x\| <= 1000 m"),
    "batch 0": (lambda b: b.update({ENV: b[ENV][:0], STATE: b[STATE][:0], "action": b["action"][:0]}), ENV,
                "batch of 0"),
}


@pytest.mark.parametrize("policy_type", ALL_TYPES)
@pytest.mark.parametrize("case", sorted(TRAIN_CASES))
def test_forward_refuses_bad_batches_naming_the_key(policy_type: str, case: str) -> None:
    change, key, message = TRAIN_CASES[case]
    batch = synthetic_batch(2, 4)
    change(batch)
    policy = trained_looking(policy_type)
    with pytest.raises(PolicyInputError, match=message) as error:
        policy.forward(batch)
    assert f"'{key}'" in str(error.value)


def test_forward_casts_float64_like_select_action() -> None:
    policy = trained_looking("scout_history_gmm")
    batch = synthetic_batch(2, 4)
    loss, _ = policy.forward(batch)
    loss64, _ = policy.forward({k: v.double() for k, v in batch.items()})
    assert torch.equal(loss, loss64)


# -- never a non-finite action ---------------------------------------------------------------------------------
@pytest.mark.parametrize("policy_type", ALL_TYPES)
def test_nan_weights_raise_instead_of_returning_nan(policy_type: str) -> None:
    policy = trained_looking(policy_type)
    with torch.no_grad():
        policy.model.policy.norm.bias[0] = float("nan")  # every token feature becomes NaN
    with pytest.raises(NonFiniteActionError, match=r"weights hold NaN or inf .*model\.policy\.norm\.bias"):
        with torch.inference_mode():
            policy.select_action(frame_with())


def test_unstable_scout_inner_loop_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    policy = trained_looking("scout", inner_lr=1e3)
    monkeypatch.setattr(policy, "_act", lambda scene, new: torch.full((2, 3), float("inf")))
    with pytest.raises(NonFiniteActionError, match=r"unstable inner loop \(inner_lr=1000.0"):
        policy.select_action(frame_with())


# -- config float fields --------------------------------------------------------------------------------------
FLOAT_CASES = [
    ("scout", "coordinate_scale_per_m", 0.0, r"coordinate_scale_per_m must be in \(0"),
    ("scout", "coordinate_scale_per_m", float("inf"), "coordinate_scale_per_m must be finite"),
    ("scout", "inner_lr", float("nan"), "inner_lr must be finite"),
    ("scout", "inner_lr", 1e30, r"inner_lr must be in \(0, 1000\]"),
    ("scout", "inner_lr", 0.0, r"inner_lr must be in \(0"),
    ("scout", "gmm_position_std_m", 0.0, r"gmm_position_std_m must be in \(0"),
    ("scout", "gmm_position_std_m", -0.01, "gmm_position_std_m must be in"),
    ("scout", "gmm_direction_std", float("-inf"), "gmm_direction_std must be finite"),
    ("scout", "dynamics_loss_weight", -1.0, r"dynamics_loss_weight must be in \[0"),
    ("scout", "reconstruction_weight", float("nan"), "reconstruction_weight must be finite"),
    ("scout", "optimizer_lr", 0.0, "optimizer_lr must be in"),
    ("scout", "optimizer_weight_decay", -1e-4, "optimizer_weight_decay must be in"),
    ("scout", "optimizer_grad_clip_norm", 0.0, "optimizer_grad_clip_norm must be in"),
    ("scout_raw_gmm", "gmm_position_std_m", 0.0, "gmm_position_std_m must be in"),
    ("scout_history_gmm", "coordinate_scale_per_m", -10.0, "coordinate_scale_per_m must be in"),
    ("scout_pearl", "kl_weight", -0.01, r"kl_weight must be in \[0"),
    ("scout_pearl", "kl_weight", float("nan"), "kl_weight must be finite"),
    ("scout_pearl", "history_dropout", 1.5, r"history_dropout must be in \[0, 1\]"),
]


@pytest.mark.parametrize("policy_type,name,value,message", FLOAT_CASES)
def test_config_float_fields_are_finite_and_in_range(policy_type: str, name: str, value: float, message: str) -> None:
    config_class = PreTrainedConfig.get_choice_class(policy_type)
    with pytest.raises(ValueError, match=message):
        config_class(device="cpu", **contract_features(SMALL_POINTS), num_points=SMALL_POINTS, **{name: value})


def test_every_float_field_of_every_config_is_checked() -> None:
    """A float field added later without a range still has to be finite (and the known ones keep their ranges)."""
    from dataclasses import fields

    for policy_type in ALL_TYPES:
        config_class = PreTrainedConfig.get_choice_class(policy_type)
        for f in fields(config_class):
            if f.type in ("float", float):
                with pytest.raises(ValueError, match=f"{f.name} must be finite"):
                    config_class(device="cpu", **{f.name: float("nan")})
