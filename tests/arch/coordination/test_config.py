from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from hhamr_arch.coordination import (
    BatteryCriterionAssigner,
    CoordinationConfigError,
    CoordinationScheme,
    HungarianAssigner,
    build_group_coordinator,
    coordination_config_from_dict,
    load_coordination_config,
)

from .helpers import GRIPPER

CONFIGS = Path(__file__).parents[3] / "configs" / "controllers" / "coordination"


def test_shipped_configs_load():
    cfg = load_coordination_config(CONFIGS / "factory.yaml")
    assert cfg.missions[0] == "freight_reception"
    assert set(cfg.tactics) == {
        "merchandise_reception",
        "standard_movement",
        "merchandise_dispatch",
    }
    assert cfg.assignment.scheme is CoordinationScheme.REPLICATED
    coord = build_group_coordinator(cfg, [GRIPPER] * 4)
    assert isinstance(coord.assigner, BatteryCriterionAssigner)
    # paper 5.2: the reception tactic is 3 x freight reception + 1 x battery charging
    t = coord.tactics.tactic_index("merchandise_reception")
    assert sorted(coord.tactics.slot_mission[t].tolist()) == [0, 0, 0, 1]

    cfg = load_coordination_config(CONFIGS / "factory_hungarian.yaml")
    coord = build_group_coordinator(
        cfg, [GRIPPER] * 4, mission_sites={"freight_reception": (1.0, 2.0)}
    )
    assert isinstance(coord.assigner, HungarianAssigner)
    assert coord.assigner.mission_sites[0].tolist() == [1.0, 2.0]


def write(tmp_path: Path, mutate) -> Path:
    data = yaml.safe_load((CONFIGS / "factory.yaml").read_text())
    mutate(data)
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize(
    ("mutate", "needle"),
    [
        (
            lambda d: d["tactics"]["standard_movement"]["slots"][0].update(mission="fr"),
            "tactics.standard_movement.slots[0].mission: unknown mission 'fr'",
        ),
        (
            lambda d: d["assignment"].update(assigner="auction"),
            "assignment.assigner: unknown assigner 'auction'; known assigners are "
            "['battery_criterion', 'consensus', 'hungarian']",
        ),
        (
            lambda d: d["assignment"]["params"].update(release_level=0.2),
            "assignment.params: release_level (0.2) must be >= charge_threshold (0.5)",
        ),
        (
            lambda d: d["assignment"]["params"].update(w_distance=1.0),
            "assignment.params.w_distance: unknown field 'w_distance'",
        ),
        (
            lambda d: d["assignment"]["params"].update(charging_mission="nap"),
            "assignment.params.charging_mission: unknown mission 'nap'",
        ),
        (lambda d: d["assignment"].update(scheme="democratic"), "assignment.scheme"),
        (lambda d: d["communication"].update(loss_probability=2), "communication.loss_probability"),
        (
            lambda d: d["communication"].update(latency=3),
            "communication.latency: unknown field 'latency'; allowed fields are "
            "['latency_ticks', 'loss_probability', 'range_m']",
        ),
        (
            lambda d: d["plan"]["transitions"][0].update(to="rush"),
            "plan.transitions[0].to: unknown state 'rush'",
        ),
        (
            lambda d: d["plan"].update(
                states=[
                    "merchandise_reception",
                    "standard_movement",
                    "merchandise_dispatch",
                    "night_shift",
                ]
            ),
            "plan.states.night_shift",
        ),
        (lambda d: d.pop("plan"), "plan: required field is missing"),
        (lambda d: d.update(tactic={}), "tactic: unknown field 'tactic'"),
    ],
)
def test_yaml_errors_name_file_and_field(tmp_path, mutate, needle):
    path = write(tmp_path, mutate)
    with pytest.raises(CoordinationConfigError) as info:
        load_coordination_config(path)
    msg = str(info.value)
    assert str(path) in msg
    assert needle in msg


def test_malformed_and_missing_files(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("missions: [a\n")
    with pytest.raises(CoordinationConfigError, match=r"line 2, column 1: invalid YAML"):
        load_coordination_config(p)
    with pytest.raises(CoordinationConfigError, match=r"nope\.yaml: coordination config not found"):
        load_coordination_config(tmp_path / "nope.yaml")


@pytest.mark.parametrize(
    "name",
    sorted(
        [f"baseline/{p.name}" for p in (CONFIGS.parent / "baseline").glob("coordination*.yaml")]
        + [f"coordination/{p.name}" for p in CONFIGS.glob("*.yaml")]
    ),
)
def test_resolved_document_reads_back_to_the_same_configuration(name: str) -> None:
    from hhamr_arch.coordination import resolved_coordination_document

    path = CONFIGS.parent / name
    cfg = load_coordination_config(path)
    doc = resolved_coordination_document(cfg)
    back = coordination_config_from_dict(doc)
    assert back.model_dump(exclude={"assignment"}) == cfg.model_dump(exclude={"assignment"})
    assert back.assigner_params() == cfg.assigner_params()
    assert back.assignment.model_dump(exclude={"params"}) == cfg.assignment.model_dump(
        exclude={"params"}
    )
    # every parameter written out, defaults included
    assert set(doc["assignment"]["params"]) == set(type(cfg.assigner_params()).model_fields)
    assert resolved_coordination_document(back) == doc
