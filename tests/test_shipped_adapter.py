"""The LoRA adapter shipped in the package: the file its card describes, and a planner that gives
legal, complete answers on held-out instances without any --adapter."""

from __future__ import annotations

import hashlib
import json
import re

import pytest

from hiddenprops.planning import plan_offline, plan_online
from hiddenprops.sim.paraphrases import paraphrases
from hiddenprops.sim.scene import sample_scene
from planners.finetuned import DEFAULT_ADAPTER, FineTunedPlanner


def test_the_adapter_is_the_one_its_card_describes():
    weights = DEFAULT_ADAPTER / "adapter_model.safetensors"
    card = (DEFAULT_ADAPTER / "README.md").read_text()
    listed = re.search(r"SHA-256 `([0-9a-f]{64})`", card).group(1)
    assert hashlib.sha256(weights.read_bytes()).hexdigest() == listed
    assert weights.stat().st_size <= 25e6
    info = json.loads((DEFAULT_ADAPTER / "training.json").read_text())
    assert info["prompt_format"] == "ranked-stack"
    # a run stopped early ships a checkpoint, and says so
    assert info["status"] == "complete" or (info["status"] == "partial" and
                                            0 < info["steps_done"] < info["steps_planned"]
                                            and f"{info['steps_done']} of the" in card)
    assert info["model"] in ("smollm2", None)
    for name in ("adapter_config.json", "dataset.card.md", "loss.png", "train_log.csv"):
        assert (DEFAULT_ADAPTER / name).is_file(), name
    assert "hiddenprops finetune" in card and "--seed" in card  # the commands that reproduce it


@pytest.fixture(scope="module")
def shipped():
    return FineTunedPlanner(device="cpu")  # no adapter given: the shipped one


def test_shipped_planner_on_held_out_instances(shipped):
    assert shipped.adapter == DEFAULT_ADAPTER and shipped.prompt_format == "ranked-stack"
    for k, seed in ((4, 987_654), (6, 987_655)):  # scene seeds far from the training ones
        scene = sample_scene(k, seed)
        boxes = list(scene.observations().values())
        text = paraphrases("weight & stability", "heldout")[seed % 50]
        plan = plan_offline(shipped, boxes, text)  # validated, and complete or an error
        assert sorted(plan.final_stack) == sorted(scene.names)
        steps = plan_online(shipped, boxes, text)
        assert sorted(steps[-1]["final_stack"]) == sorted(scene.names)


def test_shipped_adapter_refuses_another_base(tmp_path):
    from hiddenprops.errors import PlannerError

    with pytest.raises(PlannerError, match="shipped adapter is for SmolLM2"):
        FineTunedPlanner(model=str(tmp_path / "other"), device="cpu")


def test_shipped_planner_plans_the_reading_it_was_given(shipped):
    """By default the shipped planner is shown the reading in plain words: a text the parser reads
    and a text only the llm-sort reader reads are both planned heaviest at the bottom here (every
    box measured, one stable order by weight), and the plan says who read each."""
    from hiddenprops.records import BoxObservation

    boxes = [BoxObservation(name, weight_kg=kg, stability=1.0, size_m=(0.3, 0.3, 0.2))
             for name, kg in (("box1", 1.2), ("box2", 4.5), ("box3", 0.4), ("box4", 2.6))]
    assert shipped.wording == "reading"
    by_parser = plan_offline(shipped, boxes, "the more a box weighs, the lower it goes")
    by_reader = plan_offline(shipped, boxes, "heavy stuff goes down low, feathery stuff up high")
    assert (by_parser.reading, by_parser.reading_by) == ("weight", "parser")
    assert (by_reader.reading, by_reader.reading_by) == ("weight", "reader") and by_reader.reading_p >= 0.9
    assert by_parser.final_stack == by_reader.final_stack == ["box2", "box4", "box1", "box3"]
