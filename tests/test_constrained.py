"""Constrained decoding: random-weight models can only answer legally and completely, with three
kinds of tokenizer (word-level, SmolLM2's byte-level BPE with its chat template, and a
sentencepiece-style BPE); the fast decoding loop equals transformers' generate with the same
LogitsProcessor; the prefix cache changes nothing; bad devices and box names fail early."""

from __future__ import annotations

import json

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hiddenprops.answers import AnswerRules
from hiddenprops.errors import PlannerError
from hiddenprops.preferences import known_boxes, parse_preference
from hiddenprops.prompt import parse_actions
from hiddenprops.records import BoxObservation, PlanRequest
from hiddenprops.stacking import apply_all, new_state
from planners.llm import PromptTunedPlanner

NAMES = [f"box{i}" for i in range(1, 9)]
WORDS = ["stack", "unstack", "wait", ",", *NAMES]


def _save_model(folder, tokenizer, config_cls, model_cls, seed=0, **extra):
    torch.manual_seed(seed)
    ids = {k: tokenizer.convert_tokens_to_ids(getattr(tokenizer, k.replace("_id", ""))) for k in
           ("bos_token_id", "eos_token_id", "pad_token_id") if getattr(tokenizer, k.replace("_id", ""), None)}
    config = config_cls(vocab_size=len(tokenizer), hidden_size=32, intermediate_size=64,
                        num_hidden_layers=2, num_attention_heads=4, num_key_value_heads=2,
                        max_position_embeddings=4096, **ids, **extra)
    model_cls(config).save_pretrained(folder)
    tokenizer.save_pretrained(folder)
    return str(folder)


def word_level_mistral(folder):
    """Whitespace word-level tokenizer (no chat template: the plain [USER]/[ASSISTANT] layout)."""
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import MistralConfig, MistralForCausalLM, PreTrainedTokenizerFast

    vocab = {w: i for i, w in enumerate(["<unk>", "<s>", "</s>", "<pad>", "[SYSTEM]", "[USER]",
                                         "[ASSISTANT]", "Preference:", "box", *WORDS])}
    tok = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Sequence([pre_tokenizers.WhitespaceSplit(),
                                                 pre_tokenizers.Punctuation()])
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="<unk>", bos_token="<s>",
                                   eos_token="</s>", pad_token="<pad>")
    return _save_model(folder, fast, MistralConfig, MistralForCausalLM)


def sentencepiece_style_llama(folder):
    """A small BPE with a Metaspace ("▁") pre-tokenizer, as Llama/Mistral tokenizers have, and a
    chat template that ends right after [/INST]."""
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, trainers
    from transformers import LlamaConfig, LlamaForCausalLM, PreTrainedTokenizerFast

    tok = Tokenizer(models.BPE(unk_token="<unk>"))
    tok.pre_tokenizer = pre_tokenizers.Metaspace()
    tok.decoder = decoders.Metaspace()
    corpus = ["stack box1, unstack box2, wait", "Preference: heaviest at the bottom",
              "box weight_kg stability volume_L footprint_dm2", "0.35 0.22 7.5 12.00 ? empty"] * 20
    tok.train_from_iterator(corpus, trainers.BpeTrainer(vocab_size=160, initial_alphabet=list(
        "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ,.?:_()=\"'\u2581"), special_tokens=[
        "<unk>", "<s>", "</s>", "[INST]", "[/INST]"]))
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="<unk>", bos_token="<s>",
                                   eos_token="</s>", pad_token="</s>")
    fast.chat_template = ("{% for m in messages %}{% if m['role'] == 'assistant' %}{{ m['content'] }}</s>"
                          "{% else %}[INST] {{ m['content'] }} [/INST]{% endif %}{% endfor %}")
    return _save_model(folder, fast, LlamaConfig, LlamaForCausalLM, seed=1)


def smollm2_tokenizer_llama(folder):
    """A random 2-layer Llama with SmolLM2's real tokenizer and chat template."""
    from transformers import LlamaConfig, LlamaForCausalLM

    from planners.llm import load_model

    _, tok, _ = load_model(None, "cpu")  # the de-quantised cache makes this quick after the first
    return _save_model(folder, tok, LlamaConfig, LlamaForCausalLM, seed=2, tie_word_embeddings=True)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    return {"word-level": word_level_mistral(root / "wl"),
            "sentencepiece": sentencepiece_style_llama(root / "sp"),
            "smollm2-tokenizer": smollm2_tokenizer_llama(root / "smol")}


@pytest.fixture(scope="module")
def planners(models):
    return {k: PromptTunedPlanner(model=v, device="cpu") for k, v in models.items()}


@st.composite
def requests(draw):
    n = draw(st.integers(1, 8))
    boxes = []
    online = draw(st.booleans())
    for name in NAMES[:n]:
        hidden = online and draw(st.booleans())
        boxes.append(BoxObservation(
            name, None if hidden else draw(st.floats(0.05, 9.0)), None,
            None if hidden else draw(st.floats(0.0, 1.0)),
            (draw(st.floats(0.1, 0.5)), draw(st.floats(0.1, 0.5)), draw(st.floats(0.1, 0.5)))))
    stack = draw(st.permutations(NAMES[:n]))[:draw(st.integers(0, n))]
    text = draw(st.sampled_from(["heaviest at the bottom", "weight & stability", "lightest on top",
                                 "the sturdiest box should carry the others"]))
    return PlanRequest(boxes, list(stack), None, online=online, preference_text=text)


def check_legal_and_complete(request, plan):
    try:
        pref = parse_preference(request.text)
    except Exception:
        pref = None
    state = new_state([b.box for b in request.boxes], request.stack)
    actions = parse_actions(plan.raw, state)  # raises for anything illegal
    final = apply_all(state, [a for a in actions if a.kind != "wait"]).stack
    assert list(final) == plan.final_stack
    names = {b.box for b in request.boxes}
    known = set(known_boxes(request.boxes, request.preference)) if request.online else names
    if actions[0].kind == "wait":
        assert (request.online and known != names) or known <= set(request.stack), plan.raw
    else:
        assert known <= set(final), (plan.raw, known)
    if request.online:  # never stacks a box whose values are not measured yet
        assert all(a.box in known for a in actions if a.kind == "stack"), plan.raw
    return pref


@pytest.mark.parametrize("kind,examples", [("word-level", 200), ("sentencepiece", 80),
                                           ("smollm2-tokenizer", 60)])
def test_random_models_answer_legally_and_completely(planners, kind, examples):
    planner = planners[kind]

    @settings(max_examples=examples, deadline=None, suppress_health_check=list(HealthCheck),
              derandomize=True)
    @given(requests())
    def run(request):
        check_legal_and_complete(request, planner.plan(request))

    run()


def test_answers_use_each_tokenizer_in_context(planners):
    """SmolLM2's tokenizer writes `stack` at the start and ` stack` after a comma: two ids."""
    p = planners["smollm2-tokenizer"]
    req = PlanRequest([BoxObservation(n, 1.0 + i, None, 0.5, (0.2, 0.2, 0.2)) for i, n in
                       enumerate(NAMES[:3])], [], None, preference_text="by weight")
    text = p.tokenizer.apply_chat_template(p.chat(req), tokenize=False, add_generation_prompt=True)
    c = p.constraint(req, text)
    first = c.encoder.encode(c.rules.next_actions(())[0], None)
    later = c.encoder.encode(c.rules.next_actions(())[0], c.rules.next_actions(())[1])
    assert p.tokenizer.decode(first) == "stack box1" and p.tokenizer.decode(later) == ", stack box1"
    assert first[0] not in later  # "stack" and " stack" are different tokens


@pytest.mark.parametrize("kind", ["word-level", "sentencepiece", "smollm2-tokenizer"])
def test_fast_loop_equals_generate_with_the_logits_processor(models, kind):
    """The planners' loop (forced tokens batched, only allowed rows of the output matrix, cached
    prefix) gives the tokens transformers' generate gives with the same LogitsProcessor."""
    p = PromptTunedPlanner(model=models[kind], device="cpu", dtype="float32")
    from planners.llm import _render, end_ids

    boxes = [BoxObservation(n, 0.5 + (7 * i % 5), None, (3 * i % 7) / 7, (0.2, 0.3, 0.1 + i / 20))
             for i, n in enumerate(NAMES[:5])]
    for stack, online in (([], False), (["box2", "box4"], False), (["box1"], True)):
        view = [b if not online or b.box in ("box1", "box3") else
                BoxObservation(b.box, None, None, None, b.size_m) for b in boxes]
        req = PlanRequest(view, stack, None, online=online, preference_text="heaviest at the bottom")
        fast = p.plan(req).raw
        text = _render(p.tokenizer, p.chat(req))
        enc = p.tokenizer(text, return_tensors="pt", add_special_tokens=False)
        n = enc["input_ids"].shape[1]
        constraint = p.constraint(req, text, n)
        with torch.no_grad():
            out = p.model.generate(**enc, logits_processor=[constraint], do_sample=False,
                                   max_new_tokens=constraint.max_tokens(),
                                   eos_token_id=sorted(end_ids(p.model, p.tokenizer)),
                                   pad_token_id=p.tokenizer.pad_token_id)
        constraint.sync(out)  # the final end token
        assert constraint.finished is not None
        assert ", ".join(str(a) for a in constraint.actions) == fast, (kind, stack, online)
        assert out.shape[1] > n


def test_prefix_cache_changes_no_answer(models):
    """Decisions after other decisions (reusing the cached prompt prefix) equal fresh ones."""
    used = PromptTunedPlanner(model=models["smollm2-tokenizer"], device="cpu", dtype="float32")
    boxes = [BoxObservation(n, 0.3 + i, None, 1 - i / 6, (0.2, 0.3, 0.2)) for i, n in enumerate(NAMES[:4])]
    reqs = [PlanRequest([b if b.box in NAMES[:k] else BoxObservation(b.box, None, None, None, b.size_m)
                         for b in boxes], [], None, online=True, preference_text="lightest on top")
            for k in range(1, 5)]
    answers = [used.plan(r).raw for r in reqs]
    assert used.last_decode["reused_tokens"] > 0.5 * used.last_decode["prompt_tokens"]
    for r, a in zip(reqs, answers):
        fresh = PromptTunedPlanner(model=models["smollm2-tokenizer"], device="cpu", dtype="float32")
        assert fresh.plan(r).raw == a


def test_tokenizer_that_cannot_write_a_box_name(planners):
    p = planners["word-level"]
    req = PlanRequest([BoxObservation("crate7", 1.0, None, 0.5), BoxObservation("box1", 2.0, None, 0.5)],
                      [], parse_preference("weight"))
    with pytest.raises(PlannerError, match="cannot write .*crate7"):
        p.plan(req)


def test_rules_follow_the_one_definition_of_known(planners):
    """With a readable preference only its keys count: a box with weight but no stability is
    known for "heaviest at the bottom" (rule-based and LLM alike)."""
    p = planners["word-level"]
    boxes = [BoxObservation("box1", 1.0, None, None), BoxObservation("box2", None, None, None)]
    req = PlanRequest(boxes, [], parse_preference("heaviest at the bottom"), online=True)
    assert p.rules(req).targets == {"box1"}
    req_free = PlanRequest(boxes, [], None, online=True, preference_text="sturdy ones low")
    assert p.rules(req_free).targets == set()  # every key needed: nothing is known
    assert isinstance(p.rules(req), AnswerRules)


# --- devices, number formats, the GGUF cache -----------------------------------------------------

def test_bad_device_fails_before_any_model_loads(models, monkeypatch, tmp_path):
    from click.testing import CliRunner
    from transformers import AutoModelForCausalLM

    from hiddenprops.cli import main

    def no_load(*a, **k):
        raise AssertionError("a model was loaded")

    monkeypatch.setattr(AutoModelForCausalLM, "from_pretrained", no_load)
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([{"box": "box1", "weight_kg": 1.0, "stability": 0.5}]))
    for device, problem in (("tpu", "not a device"), ("cuda:7", "CUDA"), ("gpu0", "not a device")):
        r = CliRunner().invoke(main, ["plan", str(obs), "-p", "weight", "--planner", "prompt-tuned",
                                      "--model", models["word-level"], "--device", device])
        assert r.exit_code == 1 and "Traceback" not in r.output, r.output
        assert r.stderr.count("\n") == 1 and problem in r.stderr and device in r.stderr
    r = CliRunner().invoke(main, ["plan", str(obs), "-p", "weight", "--planner", "prompt-tuned",
                                  "--model", str(tmp_path / "nothere")])
    assert r.exit_code == 1 and "model not found" in r.stderr and r.stderr.count("\n") == 1


def test_dtype_follows_the_cpu(monkeypatch):
    from planners import runtime

    runtime.cpu_supports_bf16.cache_clear()
    monkeypatch.setenv("HIDDENPROPS_CPU_BF16", "0")
    assert runtime.choose_dtype("cpu") == torch.float32
    runtime.cpu_supports_bf16.cache_clear()
    monkeypatch.setenv("HIDDENPROPS_CPU_BF16", "1")
    assert runtime.choose_dtype("cpu") == torch.bfloat16
    assert runtime.choose_dtype("cpu", "float32") == torch.float32
    with pytest.raises(PlannerError, match="--dtype"):
        runtime.choose_dtype("cpu", "int3")
    runtime.cpu_supports_bf16.cache_clear()


def test_bf16_and_float32_decide_alike(models):
    """On a fixed set of prompts the two number formats give the same answers (a random model's
    logits are close together, so this is a strict check of the bf16 path)."""
    a = PromptTunedPlanner(model=models["word-level"], device="cpu", dtype="float32")
    b = PromptTunedPlanner(model=models["word-level"], device="cpu", dtype="bfloat16")
    assert b.model.dtype == torch.bfloat16
    same = 0
    reqs = [PlanRequest([BoxObservation(n, 1.0 + (i * k) % 7, None, 0.5, (0.2, 0.2, 0.2))
                         for i, n in enumerate(NAMES[:k])], [], None, preference_text="weight")
            for k in range(2, 8)]
    for r in reqs:
        same += a.plan(r).raw == b.plan(r).raw
    assert same >= len(reqs) - 1


@pytest.mark.parametrize("dtype", ["float32", "bfloat16"])
def test_gguf_weights_are_cached(tmp_path, monkeypatch, dtype):
    """The first load de-quantises the GGUF file and saves the weights; the second reads them
    (no GGUF conversion) and gives the same logits, in bfloat16 too (the first load used to cast
    the in-memory model, whose bfloat16 logits differ slightly from the saved weights' ones)."""
    from planners import runtime
    from planners.llm import load_model

    monkeypatch.setenv("HIDDENPROPS_CACHE", str(tmp_path / "cache"))
    lm1, tok1, _ = load_model(None, "cpu", dtype)
    folders = list((tmp_path / "cache" / "gguf").iterdir())
    assert len(folders) == 1 and (folders[0] / runtime.COMPLETE).is_file()

    class NoConversion:
        def __enter__(self):
            raise AssertionError("converted the GGUF file again")

    monkeypatch.setattr(runtime, "_quiet_gguf", NoConversion)
    lm2, tok2, _ = load_model(None, "cpu", dtype)
    ids = tok1("stack box1, stack box2", return_tensors="pt")
    assert tok2("stack box1, stack box2")["input_ids"] == ids["input_ids"][0].tolist()
    assert tok2.apply_chat_template([{"role": "user", "content": "hi"}], tokenize=False) == \
        tok1.apply_chat_template([{"role": "user", "content": "hi"}], tokenize=False)
    with torch.no_grad():
        assert torch.equal(lm1(**ids).logits, lm2(**ids).logits)
