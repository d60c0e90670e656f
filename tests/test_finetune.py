"""`hiddenprops finetune`: the assistant-only loss mask, training, checkpoints and resume, the
adapter in the fine-tuned planner, and bad input.  All on the tiny random model of test_llm.py."""

import json
import subprocess
import sys

import pytest
import torch
from click.testing import CliRunner
from test_bad_input import assert_clean_error
from test_llm import BOXES, make_tiny_model

from hiddenprops.cli import main
from hiddenprops.errors import HiddenPropsError, ParameterError, PlannerError
from hiddenprops.prompt import messages
from hiddenprops.training.data import DatasetError, encode, read_jsonl, segments
from hiddenprops.training.lora import checkpoints, finetune, read_log

ANSWERS = ["stack box2, stack box3, stack box1", "stack box1, stack box3, stack box2", "wait"]
PREFS = ["heaviest at the bottom", "lightest at the bottom", "heaviest at the bottom"]


def sample(pref, answer, online=False):
    return {"messages": messages(BOXES, [], pref, online=online, example=False)
            + [{"role": "assistant", "content": answer}], "meta": {"note": "test"}}


@pytest.fixture(autouse=True, scope="module")
def one_thread():
    """The tiny model trains faster on one thread, and far faster when other jobs share the CPU."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    return make_tiny_model(tmp_path_factory.mktemp("tiny"))


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    path = tmp_path_factory.mktemp("data") / "data.jsonl"
    rows = [sample(p, a, online=(a == "wait")) for p, a in zip(PREFS, ANSWERS)]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


@pytest.fixture(scope="module")
def tokenizer(tiny):
    from transformers import AutoTokenizer

    return AutoTokenizer.from_pretrained(tiny)


def answer_text(tok, enc):
    return tok.decode([t for t in enc["labels"] if t != -100])


def squash(text):
    return "".join(text.split())


# float32 unless a test asks for bf16: several tests compare weights and logits exactly
FAST = dict(batch_size=2, rank=4, alpha=8, dropout=0.05, device="cpu", max_length=512, progress=False,
            precision="float32")


# --- data and masking -----------------------------------------------------------------------------

def test_labels_cover_the_answer_and_eos_only(tokenizer, data):
    ex = read_jsonl(data)
    assert [e.line for e in ex] == [1, 2, 3]
    enc = encode(tokenizer, ex[0].messages, 1024)
    assert len(enc["labels"]) == len(enc["input_ids"])
    # the tiny word-level tokenizer decodes with spaces around the commas
    assert squash(answer_text(tokenizer, enc)) == squash(ANSWERS[0] + "</s>")
    n_answer = sum(t != -100 for t in enc["labels"])
    assert n_answer == len(tokenizer(ANSWERS[0], add_special_tokens=False)["input_ids"]) + 1
    # the answer is the end of the sequence and the prompt is what the planner renders
    assert enc["labels"][-n_answer:] == enc["input_ids"][-n_answer:]
    from planners.llm import _render

    prompt = _render(tokenizer, ex[0].messages[:-1])
    assert enc["input_ids"][:-n_answer] == tokenizer(prompt, add_special_tokens=False)["input_ids"]


def test_labels_with_a_chat_template_and_two_answers(tokenizer):
    from transformers import AutoTokenizer

    tok = AutoTokenizer.from_pretrained(tokenizer.name_or_path)
    tok.chat_template = ("{% for m in messages %}<s> {{ m['role'] }} {{ m['content'] }} </s>\n{% endfor %}"
                         "{% if add_generation_prompt %}<s> assistant {% endif %}")
    chat = [{"role": "system", "content": "plan boxes"}, {"role": "user", "content": "box1 box2"},
            {"role": "assistant", "content": "wait"}, {"role": "user", "content": "box2 box3"},
            {"role": "assistant", "content": "stack box2, stack box1"}]
    pieces = segments(tok, chat)
    assert [t for t, a in pieces if a] == ["wait </s>", "stack box2, stack box1 </s>"]
    enc = encode(tok, chat, 1024)
    assert squash(answer_text(tok, enc)) == squash("wait </s> stack box2, stack box1 </s>")
    # the template's end-of-turn ends the answer: no extra eos, the trailing newline is not trained
    assert [t for t in enc["labels"] if t != -100].count(tok.eos_token_id) == 2


def test_truncation_cuts_the_prompt_from_the_left_never_the_answer(tokenizer, data):
    msgs = read_jsonl(data)[0].messages
    full = encode(tokenizer, msgs, 4096)
    cut = encode(tokenizer, msgs, 20)
    assert len(cut["input_ids"]) == 20
    assert cut["input_ids"] == full["input_ids"][-20:] and cut["labels"] == full["labels"][-20:]
    assert squash(answer_text(tokenizer, cut)) == squash(ANSWERS[0] + "</s>")
    with pytest.raises(ValueError, match="max_length"):
        encode(tokenizer, msgs, 8)


@pytest.mark.parametrize("line, problem", [
    ('{"messages": [{"role": "user", "content": "x"}', "not valid JSON"),
    ('{"meta": {}}', "no 'messages' list"),
    ('{"messages": "hello"}', "not a list"),
    ('{"messages": [{"role": "system", "content": "s"}, {"role": "user", "content": "u"}]}',
     "no assistant turn"),
    ('{"messages": [{"role": "user", "content": "u"}, {"role": "assistant", "content": "wait"}, '
     '{"role": "user", "content": "u"}]}', "last turn is 'user'"),
    ('{"messages": [{"role": "user", "content": "u"}, {"role": "assistant", "content": 3}]}',
     "non-string content"),
    ('{"messages": [{"role": "robot", "content": "u"}, {"role": "assistant", "content": "x"}]}',
     "role 'robot'"),
])
def test_malformed_rows_name_file_and_line(tmp_path, data, line, problem):
    bad = tmp_path / "bad.jsonl"
    good = data.read_text().splitlines()
    bad.write_text("\n".join(good[:2] + ["", line] + good[2:]) + "\n")
    with pytest.raises(DatasetError, match=problem) as exc:
        read_jsonl(bad)
    assert f"{bad} line 4:" in str(exc.value)


# --- training -------------------------------------------------------------------------------------

def test_loss_falls_and_outputs_are_written(tiny, data, tmp_path):
    out = tmp_path / "run"
    # a random tiny model's logits are bounded by its small lm_head (after the final RMS norm):
    # LoRA on the projections alone cannot lower the loss far, so lm_head is adapted too here
    res = finetune(data, out, model=str(tiny), steps=30, lr=2e-2, save_every=10, seed=0,
                   target_modules=["q_proj", "v_proj", "o_proj", "up_proj", "down_proj", "lm_head"],
                   **FAST)
    rows = read_log(out / "train_log.csv")
    assert [r["step"] for r in rows] == list(range(1, 31))
    first = sum(r["loss"] for r in rows[:5]) / 5
    last = sum(r["loss"] for r in rows[-5:]) / 5
    assert last < 0.7 * first, (first, last)
    assert rows[-1]["token_accuracy"] > rows[0]["token_accuracy"]
    assert all(r["tokens"] > 0 for r in rows) and rows[-1]["elapsed_s"] >= rows[0]["elapsed_s"]
    assert (out / "adapter_config.json").is_file() and (out / "adapter_model.safetensors").is_file()
    assert (out / "loss.png").read_bytes()[:4] == b"\x89PNG"
    info = json.loads((out / "training.json").read_text())
    assert info["status"] == "complete" and info["model"] == str(tiny.resolve())
    assert info["data"] == str(data.resolve()) and info["hyperparameters"]["rank"] == 4
    assert info["final"]["loss"] == pytest.approx(rows[-1]["loss"])
    assert "lm_head" in json.loads((out / "adapter_config.json").read_text())["target_modules"]
    assert [s for s, _ in checkpoints(out)] == [10, 20, 30]


def test_adapter_reloads_into_the_fine_tuned_planner(tiny, data, tmp_path):
    from planners.finetuned import FineTunedPlanner

    out = tmp_path / "adapter"
    res = finetune(data, out, model=str(tiny), steps=4, lr=1e-2, save_every=4, **FAST)
    assert res.target_modules == ["q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj",
                                  "down_proj"]  # the automatic choice: attention and MLP
    planner = FineTunedPlanner(adapter=str(out), model=str(tiny), device="cpu", dtype="float32")
    ids = planner.tokenizer("stack box1 , stack box2 wait", return_tensors="pt")
    with torch.no_grad():
        trained = res.model(**ids).logits
        loaded = planner.model(**ids).logits
        base = planner.model.get_base_model()
        with planner.model.disable_adapter():
            plain = base(**ids).logits
    assert torch.allclose(trained, loaded, atol=1e-5)
    assert not torch.allclose(trained, plain, atol=1e-4)  # the adapter was trained
    # a checkpoint of the run loads with the run's base model and prompt format (its training.json)
    fmt = json.loads((out / "training.json").read_text())["prompt_format"]
    ckpt = FineTunedPlanner(adapter=str(out / "checkpoint-4"), model=str(tiny), device="cpu",
                            dtype="float32")
    assert ckpt.prompt_format == fmt
    with pytest.raises(PlannerError, match="trained on base model"):
        FineTunedPlanner(adapter=str(out / "checkpoint-4"), model="smollm2", device="cpu")


def adapter_weights(folder):
    from safetensors.torch import load_file

    return load_file(str(folder / "adapter_model.safetensors"))


def test_resume_after_an_interruption_equals_an_uninterrupted_run(tiny, data, tmp_path):
    opts = dict(model=str(tiny), steps=10, lr=1e-2, save_every=5, seed=3, **FAST)
    ref = finetune(data, tmp_path / "ref", **opts)
    assert ref.start_step == 0

    def stop_at_7(row):
        if row["step"] == 7:
            raise KeyboardInterrupt

    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        finetune(data, run, callback=stop_at_7, **opts)
    assert [s for s, _ in checkpoints(run)] == [5]
    assert [r["step"] for r in read_log(run / "train_log.csv")] == list(range(1, 8))
    assert not (run / "adapter_config.json").exists()
    res = finetune(data, run, **opts)
    assert res.start_step == 5
    rows = read_log(run / "train_log.csv")
    assert [r["step"] for r in rows] == list(range(1, 11))  # no step twice
    ref_rows = read_log(tmp_path / "ref" / "train_log.csv")
    assert [r["loss"] for r in rows] == pytest.approx([r["loss"] for r in ref_rows], abs=1e-5)
    a, b = adapter_weights(tmp_path / "ref"), adapter_weights(run)
    assert a.keys() == b.keys()
    for k in a:
        assert torch.allclose(a[k], b[k], atol=1e-6), k
    # a finished run resumes to nothing; --no-resume over it is refused
    again = finetune(data, run, **opts)
    assert again.start_step == 10 and again.tokens == 0
    with pytest.raises(ParameterError, match="earlier run"):
        finetune(data, run, resume=False, **opts)


# --- the command line -----------------------------------------------------------------------------

def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_cli_trains_and_refuses_another_runs_folder(tiny, data, tmp_path):
    out = tmp_path / "cli"
    r = invoke("finetune", data, "--out", out, "--model", tiny, "--steps", 3, "--batch-size", 2,
               "--rank", 4, "--save-every", 2, "--device", "cpu", "--max-length", 512)
    assert r.exit_code == 0, r.output
    assert "trained 3 steps on 3 samples" in r.stdout and (out / "adapter_config.json").is_file()
    before = (out / "adapter_model.safetensors").read_bytes()
    other = tmp_path / "other.jsonl"
    other.write_text(data.read_text().splitlines()[0] + "\n")
    r = invoke("finetune", other, "--out", out, "--model", tiny, "--steps", 3, "--device", "cpu")
    assert_clean_error(r, [str(out)], "another training run", tmp_path)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "adapter_config.json").write_text("{}")
    r = invoke("finetune", data, "--out", foreign, "--model", tiny, "--steps", 3, "--device", "cpu")
    assert_clean_error(r, [str(foreign)], "did not make", tmp_path)
    assert (out / "adapter_model.safetensors").read_bytes() == before  # nothing overwritten
    assert (foreign / "adapter_config.json").read_text() == "{}"


def test_cli_malformed_row(tiny, data, tmp_path):
    bad = tmp_path / "data.jsonl"
    lines = data.read_text().splitlines()
    row = json.loads(lines[1])
    row["messages"] = row["messages"][:-1]
    bad.write_text("\n".join([lines[0], json.dumps(row), lines[2]]) + "\n")
    r = invoke("finetune", bad, "--out", tmp_path / "out", "--model", tiny, "--steps", 2)
    assert_clean_error(r, [str(bad), "line 2"], "no assistant turn", tmp_path)
    assert not (tmp_path / "out").exists()


def test_cli_base_model_not_found(data, tmp_path):
    r = invoke("finetune", data, "--out", tmp_path / "out", "--model", tmp_path / "no-model", "--steps", 2)
    assert_clean_error(r, [str(tmp_path / "no-model")], "model not found", tmp_path)
    assert not (tmp_path / "out").exists()


def test_cli_adapter_for_another_base_is_rejected_by_plan(tiny, data, tmp_path):
    out = tmp_path / "adapter"
    finetune(data, out, model=str(tiny), steps=1, save_every=1, **FAST)
    obs = tmp_path / "obs.json"
    obs.write_text(json.dumps([b.to_dict() for b in BOXES]))

    def plan_with(model):
        return invoke("plan", obs, "-p", "weight", "--planner", "fine-tuned", "--adapter", out,
                      "--model", model, "--device", "cpu")
    # same shapes, other weights: peft would load it; training.json names the real base
    twin = make_tiny_model(tmp_path / "twin", seed=1)
    assert_clean_error(plan_with(twin), [str(out), str(tiny.resolve())], "trained on base model", tmp_path)
    # an adapter without training.json (made elsewhere) onto another shape: peft's check
    (out / "training.json").unlink()
    other = make_tiny_model(tmp_path / "other", hidden=48, seed=1)
    assert_clean_error(plan_with(other), [str(out)], "does not fit base model", tmp_path)
    # the right base loads (the tiny random model may still answer nonsense, which is another error)
    r = plan_with(tiny)
    assert "base model" not in r.stderr, r.stderr


def test_finetune_help_loads_no_torch():
    code = ("import sys\nfrom hiddenprops.cli import main\n"
            "try:\n    main(['finetune', '--help'])\nexcept SystemExit as e:\n    assert e.code in (0, None)\n"
            "print('HEAVY', sorted(m for m in ('torch', 'transformers', 'peft', 'accelerate') "
            "if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "HEAVY []" in out and "--save-every" in out


def test_bf16_autocast_training_with_top_layers_only(tiny, data, tmp_path):
    """precision="bf16": frozen base weights in bfloat16, LoRA weights and optimizer in float32;
    layers=[1]: only the top layer is adapted.  The loss falls over a few steps."""
    out = tmp_path / "bf16"
    opts = {**FAST, "precision": "bf16"}
    res = finetune(data, out, model=str(tiny), steps=12, lr=2e-2, save_every=12, layers=[1], **opts)
    info = json.loads((out / "training.json").read_text())
    assert info["precision"] == "bf16 autocast" and info["hyperparameters"]["layers"] == [1]
    lora = {n: p for n, p in res.model.named_parameters() if "lora_" in n}
    assert lora and all(p.dtype == torch.float32 for p in lora.values())
    assert all(".layers.1." in n for n in lora)  # nothing adapted in layer 0
    assert res.loss < res.first_loss


def test_a_failed_setup_leaves_no_output_folder(tiny, data, tmp_path):
    """A bad target module (found only once the model is loaded) leaves nothing behind."""
    out = tmp_path / "out"
    with pytest.raises(HiddenPropsError, match="target modules"):
        finetune(data, out, model=str(tiny), steps=1, target_modules=["no_such_proj"], **FAST)
    assert not out.exists()


def test_training_continues_from_an_adapter_and_refuses_one_that_does_not_fit(tiny, data, tmp_path):
    """--init-adapter: the run starts from that adapter's weights (a fresh LoRA starts with B = 0,
    so its first loss is the base model's); an adapter with another rank, or a folder that holds
    no adapter, is refused before any training, naming the problem."""
    opts = dict(model=str(tiny), save_every=10, seed=0, target_modules=["q_proj", "v_proj"], **FAST)
    first = finetune(data, tmp_path / "a", steps=10, lr=2e-2, **opts)
    assert first.loss < first.first_loss
    # a negligible learning rate: the continued run's weights stay those it started from
    cont = finetune(data, tmp_path / "b", steps=1, lr=1e-12, init_adapter=tmp_path / "a", **opts)
    a, b = adapter_weights(tmp_path / "a"), adapter_weights(tmp_path / "b")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.allclose(a[k], b[k], atol=1e-6), k
    # ... and its first step (the same seed, so the same batch as the first run's step 1, where
    # the LoRA was still zero) already has the trained adapter's lower loss
    assert cont.first_loss < first.first_loss - 0.05
    cfg = json.loads((tmp_path / "b" / "training.json").read_text())["hyperparameters"]["init_adapter"]
    assert cfg["path"] == str((tmp_path / "a").resolve()) and len(cfg["sha256"]) == 64
    with pytest.raises(ParameterError, match="adapter has r 4, this run --rank 8"):
        finetune(data, tmp_path / "c", steps=1, lr=1e-3, init_adapter=tmp_path / "a",
                 **{**opts, "rank": 8})
    assert not (tmp_path / "c").exists()
    # a checkpoint has no training.json of its own: its run's is checked (here: another format)
    import shutil

    shutil.copytree(tmp_path / "a", tmp_path / "a2")
    info = json.loads((tmp_path / "a2" / "training.json").read_text())
    (tmp_path / "a2" / "training.json").write_text(json.dumps({**info, "prompt_format": "ranked"}))
    assert not (tmp_path / "a2" / "checkpoint-10" / "training.json").exists()
    with pytest.raises(ParameterError, match="trained with prompt_format 'ranked'"):
        finetune(data, tmp_path / "e", steps=1, lr=1e-3, init_adapter=tmp_path / "a2" / "checkpoint-10", **opts)
    r = invoke("finetune", data, "--out", tmp_path / "d", "--model", tiny, "--steps", 1,
               "--device", "cpu", "--init-adapter", tmp_path)
    assert r.exit_code == 1 and "not a LoRA adapter folder" in r.output
    assert len(r.output.strip().splitlines()) == 1 and "Traceback" not in r.output


def test_a_reading_run_with_unclear_answers_says_so_in_training_json(tiny, tmp_path):
    # llm-sort adds "unclear" to a reader's choices only when its run's training.json says it learned it
    from hiddenprops.sim.readings import reading_sample

    for answers, said in ((["weight", "size ascending"], None), (["weight", "unclear"], "readings and 'unclear'")):
        data = tmp_path / f"r{len(answers)}{answers[-1]}.jsonl"
        data.write_text("".join(json.dumps(reading_sample(f"text {i}", a, "train")) + "\n"
                                for i, a in enumerate(answers * 2)))
        out = tmp_path / f"run-{answers[-1]}"
        finetune(data, out, model=str(tiny), steps=1, seed=0, **FAST)
        info = json.loads((out / "training.json").read_text())
        assert info["prompt_format"] == "reading" and info.get("answers") == said
