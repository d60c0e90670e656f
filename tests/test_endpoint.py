"""--endpoint: the LLM planners on an OpenAI-compatible server.  Error paths against a small local
HTTP server that answers what a broken server would (401, 404, malformed replies, silence); the
legal-answer list and the constraint each server type is sent.  The test against a real server
running the real model is tests/test_endpoint_server.py (pip install -e '.[serve]')."""

from __future__ import annotations

import json
import socket
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from hiddenprops.answers import AnswerRules
from hiddenprops.errors import PlannerError, PlannerOutputError
from hiddenprops.planning import get_planner, plan_offline
from hiddenprops.records import BoxObservation
from planners.remote import gbnf, legal_answers

BOXES = [BoxObservation("box1", 1.2, 0.01, 0.9, (0.3, 0.2, 0.2)),
         BoxObservation("box2", 3.4, 0.01, 0.3, (0.2, 0.2, 0.1)),
         BoxObservation("box3", 0.5, 0.01, 0.6, (0.4, 0.3, 0.25))]


class Fake(BaseHTTPRequestHandler):
    """Answers per the class attributes: status, body of chat completions, owner of the models."""

    status = 200
    delay = 0.0
    reply = "stack box2, stack box1, stack box3"
    owner = "vllm"
    seen: list = []

    def log_message(self, *a):
        pass

    def _send(self, code, obj):
        data = json.dumps(obj).encode() if not isinstance(obj, bytes) else obj
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def do_GET(self):
        if self.path.endswith("/models"):
            return self._send(200, {"object": "list", "data": [{"id": "m", "object": "model", "owned_by": self.owner}]})
        self._send(404, {"error": "no"})

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).seen.append(body)
        if self.delay:
            import time

            time.sleep(self.delay)
        if self.status != 200:
            return self._send(self.status, {"error": {"message": f"status {self.status}", "type": "x"}})
        if self.reply is None:
            return self._send(200, b'{"nonsense": true}')
        self._send(200, {"id": "1", "object": "chat.completion", "created": 0, "model": body["model"],
                         "choices": [{"index": 0, "finish_reason": "stop",
                                      "message": {"role": "assistant", "content": self.reply}}]})


@pytest.fixture
def fake():
    handler = type("H", (Fake,), {"seen": []})
    srv = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield handler, f"http://127.0.0.1:{srv.server_address[1]}/v1"
    srv.shutdown()


def test_legal_answers_are_every_complete_answer():
    rules = AnswerRules.for_question(["box1", "box2", "box3"], [], [], online=False)
    answers = legal_answers(rules)
    assert len(answers) == 6 and "stack box2, stack box1, stack box3" in answers
    rules = AnswerRules.for_question(["box1", "box2", "box3"], ["box3"], ["box1", "box3"], online=True)
    assert "unstack box3, stack box1, stack box3" in legal_answers(rules)
    assert legal_answers(AnswerRules.for_question([f"b{i}" for i in range(8)], [], [], False), limit=100) is None
    assert gbnf(["wait", "stack box1"]) == 'root ::= "wait" | "stack box1"\n'


@pytest.mark.parametrize("owner,field", [("vllm", "structured_outputs"), ("me", "grammar")])
def test_the_server_gets_its_own_constraint_and_the_answer_is_validated(fake, owner, field):
    handler, url = fake
    handler.owner = owner
    planner = get_planner("prompt-tuned", endpoint=url)
    plan = plan_offline(planner, BOXES, "heaviest at the bottom")
    assert plan.final_stack == ["box2", "box1", "box3"]
    sent = handler.seen[-1]
    assert sent["model"] == "m" and sent["temperature"] == 0.0 and field in sent
    if field == "structured_outputs":
        assert len(sent["structured_outputs"]["choice"]) == 6


def test_an_illegal_answer_despite_the_constraint_is_retried_then_an_error(fake):
    handler, url = fake
    handler.reply = "stack box2, stack box2"
    with pytest.raises(PlannerOutputError, match="127.0.0.1.*not legal despite the vllm constraint"):
        plan_offline(get_planner("prompt-tuned", endpoint=url), BOXES, "heaviest at the bottom")
    assert len(handler.seen) == 2  # one retry


@pytest.mark.parametrize("status,message", [(401, "refused the API key"), (404, "model 'm' not found"),
                                            (500, "answered 500")])
def test_server_errors_are_one_line_naming_the_url(fake, status, message):
    handler, url = fake
    handler.status = status
    planner = get_planner("prompt-tuned", endpoint=url)
    planner.remote.client = planner.remote.client.with_options(max_retries=0)
    with pytest.raises(PlannerError, match=message) as err:
        plan_offline(planner, BOXES, "heaviest at the bottom")
    assert url.split("/v1")[0] in str(err.value) and "\n" not in str(err.value)


def test_a_malformed_reply_and_a_refused_connection(fake):
    handler, url = fake
    handler.reply = None
    with pytest.raises(PlannerError, match="malformed reply"):
        plan_offline(get_planner("prompt-tuned", endpoint=url), BOXES, "heaviest at the bottom")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(PlannerError, match="cannot connect"):
        p = get_planner("prompt-tuned", endpoint=f"http://127.0.0.1:{port}/v1", model="x", server="plain")
        p.remote.client = p.remote.client.with_options(max_retries=0)
        plan_offline(p, BOXES, "heaviest at the bottom")


def test_cli_endpoint_errors(fake):
    from click.testing import CliRunner

    from hiddenprops.cli import main

    _, url = fake
    r = CliRunner().invoke(main, ["plan", "sample_recordings", "-c", "calibration/sample.toml", "-p",
                                  "heaviest at the bottom", "--endpoint", url])
    assert r.exit_code == 1 and "takes no --endpoint option" in r.stderr
    r = CliRunner().invoke(main, ["plan", "sample_recordings", "-p", "heaviest at the bottom", "--planner",
                                  "prompt-tuned", "--server", "vllm"])
    assert r.exit_code == 2 and "go with --endpoint" in r.output


def test_a_server_that_does_not_answer_in_time(fake):
    from planners.remote import RemoteChat

    handler, url = fake
    handler.delay = 2.0
    chat = RemoteChat(url, model="m", server="plain", timeout_s=0.3, max_retries=0)
    with pytest.raises(PlannerError, match=r"127\.0\.0\.1.*did not answer in time"):
        chat.answer([{"role": "user", "content": "hi"}], None)
