"""llm-sort: decoding restricted to the valid readings (checked against full forward passes on a
random model), its probability, refusal below min_p, the solver's plan for the reading, and bad
adapters."""

from __future__ import annotations

import json
import math

import pytest
import torch
from test_constrained import smollm2_tokenizer_llama, word_level_mistral

from hiddenprops.errors import PlannerError
from hiddenprops.planning import plan_offline, plan_online
from hiddenprops.preferences import PreferenceError, all_readings, from_canonical, parse_preference
from hiddenprops.records import BoxObservation
from planners.constrained import ChoiceTrie, choose, encode_in_context
from planners.llm import _render, end_ids
from planners.llm_sort import LLMSortPlanner, ReadingRefused
from planners.rule_based import RuleBasedPlanner

BOXES = [BoxObservation("box1", 1.2, 0.01, 0.9, (0.30, 0.20, 0.20)),
         BoxObservation("box2", 3.4, 0.01, 0.3, (0.20, 0.20, 0.10)),
         BoxObservation("box3", 0.5, 0.01, 0.6, (0.40, 0.30, 0.25)),
         BoxObservation("box4", 2.0, 0.01, 0.8, (0.25, 0.25, 0.30))]


@pytest.fixture(scope="module")
def random_model(tmp_path_factory):
    return smollm2_tokenizer_llama(tmp_path_factory.mktemp("rm") / "smol")


@pytest.fixture(scope="module")
def planner(random_model):
    # (a random model's reading, not checked against the text: these tests are about decoding)
    return LLMSortPlanner(model=random_model, device="cpu", dtype="float32", min_p=0.0, check=False)


def test_all_readings_are_the_valid_canonical_names():
    names = all_readings(3)
    assert len(names) == 4 * 2 + 4 * 3 * 4 + 4 * 3 * 2 * 8 == len(set(names))
    for n in names:
        assert from_canonical(n).name == n
    assert "weight & stability ascending" in names and "weight & weight" not in names


def _reference(model, prompt_ids, trie):
    """Greedy over the trie with a full forward pass per step (no cache): answer, probability."""
    ids, node, logp = list(prompt_ids), 0, 0.0
    while True:
        children = trie.nodes[node]
        ends = trie.end_ids if node in trie.final else []
        allowed = list(children) + ends
        if not children:
            break
        with torch.no_grad():
            logits = model(input_ids=torch.tensor([ids])).logits[0, -1].float()
        lps = torch.log_softmax(logits[allowed], 0)
        end = float(torch.logsumexp(lps[len(children):], 0)) if ends else -math.inf
        best = int(torch.argmax(lps[:len(children)]))
        if end >= float(lps[best]):
            logp += end
            break
        logp += float(lps[best])
        ids.append(allowed[best])
        node = children[allowed[best]]
    return trie.final[node], math.exp(logp)


@pytest.mark.parametrize("text", ["heaviest at the bottom", "put the wobbly ones up high",
                                  "sort by the colour of the label", "first wide, then light"])
def test_choice_decoding_matches_full_forward_passes(planner, text):
    prompt = _render(planner.tokenizer, planner.chat(text))
    ids = list(planner.tokenizer(prompt, add_special_tokens=False)["input_ids"])
    trie = ChoiceTrie(planner.tokenizer, prompt, planner.choices, end_ids(planner.model, planner.tokenizer))
    assert sorted(trie.final.values()) == sorted(all_readings(3))
    got, p = choose(planner.model, ids, trie)
    want, p_want = _reference(planner.model, ids, trie)
    assert got == want and got in all_readings(3)
    assert 0.0 < p <= 1.0 and p == pytest.approx(p_want, rel=1e-4)
    # the planner's cached reader (prefix cache shared between texts) gives the same answer
    assert planner.read_text(text) == (got, pytest.approx(p, rel=1e-4))


def test_plan_is_the_solvers_plan_for_the_reading(planner):
    plan = plan_offline(planner, BOXES, None, text="put the wobbly ones up high")
    name = plan.reading
    assert name in all_readings(3) and 0 < plan.reading_p <= 1
    want = RuleBasedPlanner().plan(
        __import__("hiddenprops.records", fromlist=["PlanRequest"]).PlanRequest(BOXES, [], from_canonical(name)))
    assert plan.final_stack == want.final_stack
    steps = plan_online(planner, BOXES, None, text="put the wobbly ones up high")
    assert steps[-1]["reading"] == name and sorted(steps[-1]["final_stack"]) == sorted(b.box for b in BOXES)


def test_below_min_p_it_refuses(random_model, planner):
    text = "stack them nicely from the bottom up"  # no key, no clause the parser reads: min_p decides
    _, p = planner.read_text(text)
    strict = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model,
                            min_p=min(1.0, p + 1e-3))
    with pytest.raises(ReadingRefused, match="probability"):
        plan_offline(strict, BOXES, None, text=text)
    with pytest.raises(PlannerError, match="min_p"):
        LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model, min_p=1.5)


def test_parser_first_takes_the_parsers_reading(random_model, planner):
    hybrid = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model,
                            parser_first=True, min_p=0.99)
    text = "don't put heavy boxes on top"
    assert hybrid.read(text) == (parse_preference(text).name, 1.0, "parser")
    plan = plan_offline(hybrid, BOXES, None, text=text)
    assert plan.final_stack == ["box2", "box4", "box1", "box3"]  # heaviest first, by weight


def test_a_tokenizer_that_cannot_write_the_readings_is_one_error(tmp_path):
    folder = word_level_mistral(tmp_path / "wl")
    p = LLMSortPlanner(model=folder, device="cpu", dtype="float32")
    with pytest.raises(PlannerError, match="cannot write"):
        p.read_text("heaviest at the bottom")
    with pytest.raises(PlannerError, match="cannot write"):
        encode_in_context(p.tokenizer, "[ASSISTANT] ", "weight & stability")


def test_an_adapter_for_planning_is_refused(tmp_path, random_model):
    (tmp_path / "adapter_config.json").write_text("{}")
    (tmp_path / "training.json").write_text(json.dumps({"prompt_format": "compact"}))
    with pytest.raises(PlannerError, match="not on reading"):
        LLMSortPlanner(model=random_model, adapter=str(tmp_path))
    with pytest.raises(PlannerError, match="not a LoRA adapter"):
        LLMSortPlanner(model=random_model, adapter=str(tmp_path / "nothing"))
    # a checkpoint of a planning run carries no training.json: its run's is checked
    (tmp_path / "checkpoint-5").mkdir()
    (tmp_path / "checkpoint-5" / "adapter_config.json").write_text("{}")
    with pytest.raises(PlannerError, match="not on reading"):
        LLMSortPlanner(model=random_model, adapter=str(tmp_path / "checkpoint-5"))


@pytest.mark.parametrize("text,model_reading,refused", [
    # a key the text never names
    ("Size matters most: big ones at the bottom. Weight only breaks ties, and then the light one goes "
     "below the heavy one.", "size & weight ascending & stability ascending", "stability"),
    # ties spoken of, one key read
    ("Stable boxes first. Among equally stable ones, the lighter box goes up top.", "stability", "second rule"),
    # a clause the parser reads alone says the other way
    ("I want the heaviest on top. If weights match, go by footprint, wide ones on top too.",
     "weight ascending & footprint", "wide ones on top too"),
    # ... and the readings that agree pass
    ("I want the heaviest on top. If weights match, go by footprint, wide ones on top too.",
     "weight ascending & footprint ascending", None),
    ("Size matters most: big ones at the bottom. Weight only breaks ties, and then the light one goes "
     "below the heavy one.", "size & weight ascending", None),
])
def test_a_model_reading_that_contradicts_the_text_is_refused(random_model, planner, monkeypatch,
                                                               text, model_reading, refused):
    checked = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model, min_p=0.5)
    monkeypatch.setattr(checked, "read_text", lambda t: (model_reading, 0.9))
    with pytest.raises(PreferenceError):
        parse_preference(text)  # only the model reads it
    if refused is None:
        assert checked.read(text) == (model_reading, 0.9, "model")
    else:
        with pytest.raises(ReadingRefused, match="disagrees") as err:
            checked.read(text)
        assert refused in str(err.value) and "\n" not in str(err.value)
    unchecked = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model, min_p=0.5,
                               check=False)
    monkeypatch.setattr(unchecked, "read_text", lambda t: (model_reading, 0.9))
    assert unchecked.read(text) == (model_reading, 0.9, "model")


def test_a_reading_the_parsers_clauses_confirm_is_taken_under_min_p(random_model, planner, monkeypatch):
    text = "Light to heavy going up. Same weight: shaky ones first."
    with pytest.raises(PreferenceError):
        parse_preference(text)
    for reading, ok in (("weight ascending & stability ascending", True), ("weight ascending & stability", False)):
        p = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model)  # min_p 0.97
        monkeypatch.setattr(p, "read_text", lambda t: (reading, 0.5))
        if ok:
            assert p.read(text) == (reading, 0.5, "model")
        else:
            with pytest.raises(ReadingRefused):
                p.read(text)
    # under confirm_p, or with the check off, min_p alone decides
    for kw in ({"confirm_p": 0.6}, {"check": False}):
        p = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model, **kw)
        monkeypatch.setattr(p, "read_text", lambda t: ("weight ascending & stability ascending", 0.5))
        with pytest.raises(ReadingRefused, match="probability 0.50 < 0.97"):
            p.read(text)
    with pytest.raises(PlannerError, match="confirm_p"):
        LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model, confirm_p=2)


def test_a_one_key_reading_its_first_clause_states_is_taken_from_stated_p(random_model, planner, monkeypatch):
    """A list said from the top that the parser cannot read, whose "narrower ... down to the floor"
    says the key and its direction: a one-key reading that agrees is acted on from STATED_P (0.6);
    below it, or another reading, min_p decides."""
    from planners.llm_sort import STATED_P

    text = "reading from the top: the widest base, then narrower and narrower bases down to the floor"
    with pytest.raises(PreferenceError):
        parse_preference(text)
    assert STATED_P == 0.6
    for reading, prob, ok in (("footprint ascending", 0.7, True), ("footprint ascending", 0.55, False),
                              ("footprint", 0.7, False)):
        p = LLMSortPlanner(loaded=(planner.model, planner.tokenizer, "cpu"), model=random_model)
        monkeypatch.setattr(p, "read_text", lambda t: (reading, prob))
        if ok:
            assert p.read(text) == (reading, prob, "model")
        else:
            with pytest.raises(ReadingRefused):
                p.read(text)


def test_a_reader_trained_to_answer_unclear_refuses_with_it(tmp_path, random_model, planner, monkeypatch):
    loaded = (planner.model, planner.tokenizer, "cpu")
    (tmp_path / "adapter_config.json").write_text("{}")
    (tmp_path / "training.json").write_text(json.dumps({"prompt_format": "reading"}))
    assert "unclear" not in LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path)).choices
    (tmp_path / "training.json").write_text(json.dumps({"prompt_format": "reading", "answers": "readings and 'unclear'"}))
    p = LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path), min_p=0.0)
    assert p.choices == all_readings(3) + ["unclear"]
    name, prob = p.read_text("heavy boxes at the bottom, maybe")  # a real decode over 249 choices
    assert name in p.choices and 0.0 < prob <= 1.0
    text = "heaviest at the bottom, or was it the lightest?"
    monkeypatch.setattr(p, "read_text", lambda t: ("unclear", 0.99))
    with pytest.raises(ReadingRefused, match="no single reading") as err:
        p.read(text)
    assert "\n" not in str(err.value)
    with pytest.raises(ReadingRefused):
        plan_offline(p, BOXES, None, text=text)


def test_a_reader_may_name_the_min_p_it_was_chosen_at(tmp_path, random_model, planner):
    loaded = (planner.model, planner.tokenizer, "cpu")
    (tmp_path / "adapter_config.json").write_text("{}")
    info = {"prompt_format": "reading", "answers": "readings and 'unclear'"}
    (tmp_path / "training.json").write_text(json.dumps(info))
    assert LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path)).min_p == 0.9
    (tmp_path / "training.json").write_text(json.dumps({**info, "min_p": 0.97}))
    assert LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path)).min_p == 0.97
    # the option still wins; a bad value in the file is a one-line error naming it
    assert LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path), min_p=0.5).min_p == 0.5
    (tmp_path / "training.json").write_text(json.dumps({**info, "min_p": 3}))
    with pytest.raises(PlannerError, match="training.json's min_p must be in") as err:
        LLMSortPlanner(loaded=loaded, model=random_model, adapter=str(tmp_path))
    assert str(tmp_path) in str(err.value) and "\n" not in str(err.value)


def test_a_misspelt_text_is_acted_on_when_the_parser_and_the_model_read_it_mended_alike(random_model, planner,
                                                                                       monkeypatch):
    text = "pls heavist on botom, ligthest on top"
    mended = "pls heaviest on bottom, lightest on top"
    with pytest.raises(PreferenceError):
        parse_preference(text)  # the parser alone refuses it (it names 'bottom' as a guess)
    loaded = (planner.model, planner.tokenizer, "cpu")

    def reader(answer):
        seen = []
        return seen, lambda t: (seen.append(t), answer)[1]

    agree = LLMSortPlanner(loaded=loaded, model=random_model)  # min_p 0.97
    seen, fake = reader(("weight", 0.6))
    monkeypatch.setattr(agree, "read_text", fake)
    assert agree.read(text) == ("weight", 0.6, "spelling")  # two readers agree: min_p does not apply
    assert seen == [mended]
    plan = plan_offline(agree, BOXES, None, text=text)
    assert plan.final_stack == ["box2", "box4", "box1", "box3"]  # heaviest first
    assert plan.to_dict()["reading_text"] == mended and plan.to_dict()["reading_by"] == "spelling"

    disagree = LLMSortPlanner(loaded=loaded, model=random_model)
    monkeypatch.setattr(disagree, "read_text", reader(("weight ascending", 0.99))[1])
    with pytest.raises(ReadingRefused, match="'botom' as 'bottom'") as err:
        disagree.read(text)
    assert "'weight'" in str(err.value) and "\n" not in str(err.value)

    # a mended text the parser still cannot read goes to the model mended, checked as usual
    other = "stack the heavist ones where they feel right"
    model = LLMSortPlanner(loaded=loaded, model=random_model, min_p=0.5)
    seen, fake = reader(("weight", 0.9))
    monkeypatch.setattr(model, "read_text", fake)
    assert model.read(other) == ("weight", 0.9, "model") and seen == ["stack the heaviest ones where they feel right"]

    off = LLMSortPlanner(loaded=loaded, model=random_model, spelling=False)
    seen, fake = reader(("weight", 0.99))
    monkeypatch.setattr(off, "read_text", fake)
    assert off.read(text) == ("weight", 0.99, "model") and seen == [text]
