"""LLM planners on an OpenAI-compatible model server (``--endpoint URL``): vLLM, llama.cpp's
server (or llama-cpp-python's), Ollama, or any other.

Chat completions go through the ``openai`` package.  The answer is constrained by the server's
own mechanism to the legal, complete answers of the question (enumerated from
:class:`hiddenprops.answers.AnswerRules`, at most :data:`MAX_CHOICES`):

- vLLM: ``extra_body={"structured_outputs": {"choice": [...]}}`` (the ``guided_*`` fields were
  removed in vLLM 0.12);
- llama.cpp: ``grammar``, a GBNF grammar whose root is the alternatives;
- Ollama: a JSON schema (``response_format``) whose ``answer`` is an enum of the alternatives;
- plain: no constraint.

``server="auto"`` asks the server what it is (``/v1/models`` owner, Ollama's ``/api/version``,
llama.cpp's ``/props``).  Every answer is validated as any planner's; an illegal one (plain, or a
server that ignored the constraint) gets one retry that shows the model the error, then a
:class:`~hiddenprops.errors.PlannerOutputError` naming the URL.  A refused connection, a timeout,
a 401, a 404 model and a malformed reply are one-line :class:`~hiddenprops.errors.PlannerError`
naming the URL.  Timeouts and retries with exponential backoff are the openai client's
(``timeout_s``, ``max_retries``).
"""

from __future__ import annotations

import json
import os
from urllib.parse import urlparse

from hiddenprops.errors import PlannerError

SERVERS = ("auto", "vllm", "llama.cpp", "ollama", "plain")
#: more legal answers than this (7+ boxes) are not sent as a list: the answer is validated instead
MAX_CHOICES = 5040


def legal_answers(rules, limit: int = MAX_CHOICES) -> list[str] | None:
    """Every legal, complete answer text of ``rules`` (depth first), or None when there are more
    than ``limit``."""
    from hiddenprops.answers import answer_text

    out: list[str] = []

    def walk(actions):
        if rules.can_end(actions):
            out.append(answer_text(actions))
            if len(out) > limit:
                raise OverflowError
        for a in rules.next_actions(actions):
            walk(actions + [a])

    try:
        walk([])
    except OverflowError:
        return None
    return out


def gbnf(choices: list[str]) -> str:
    """A GBNF grammar that accepts exactly ``choices``."""
    return "root ::= " + " | ".join(json.dumps(c) for c in choices) + "\n"


def _base(url: str) -> str:
    u = url.rstrip("/")
    return u if u.endswith("/v1") else u + "/v1"


class RemoteChat:
    """One OpenAI-compatible endpoint.  ``model``: the server's model name (None: the first it
    lists).  ``api_key_env``: the environment variable holding the key (none needed when unset)."""

    def __init__(self, url: str, model: str | None = None, api_key_env: str = "OPENAI_API_KEY",
                 server: str = "auto", timeout_s: float = 60.0, max_retries: int = 2):
        if server not in SERVERS:
            raise PlannerError(f"unknown --server {server!r} (use {', '.join(SERVERS)})")
        parsed = urlparse(url)
        if parsed.scheme not in ("http", "https") or not parsed.netloc:
            raise PlannerError(f"{url}: not an http(s) URL of an OpenAI-compatible server")
        try:
            import openai
        except ImportError:
            raise PlannerError("--endpoint needs the openai package: pip install 'hiddenprops[llm]'") from None
        self.openai = openai
        self.url = url
        self.base = _base(url)
        key = os.environ.get(api_key_env or "", "") or "not-needed"
        self.client = openai.OpenAI(base_url=self.base, api_key=key, timeout=timeout_s,
                                    max_retries=max_retries)
        self.api_key_env = api_key_env
        self.model = model or self._first_model()
        self.server = self._detect() if server == "auto" else server

    # --- errors ----------------------------------------------------------------------------------
    def _error(self, exc) -> PlannerError:
        o = self.openai
        if isinstance(exc, o.APITimeoutError):
            return PlannerError(f"{self.url}: the server did not answer in time (timeout)")
        if isinstance(exc, o.APIConnectionError):
            return PlannerError(f"{self.url}: cannot connect (connection refused or no server there)")
        if isinstance(exc, o.AuthenticationError):
            return PlannerError(f"{self.url}: the server refused the API key (401); set ${self.api_key_env}")
        if isinstance(exc, o.NotFoundError):
            return PlannerError(f"{self.url}: model {self.model!r} not found on the server (404)")
        if isinstance(exc, o.APIStatusError):
            return PlannerError(f"{self.url}: the server answered {exc.status_code}: "
                                f"{str(exc.message).splitlines()[0][:160]}")
        return PlannerError(f"{self.url}: {type(exc).__name__}: {str(exc).splitlines()[0][:160] if str(exc) else ''}")

    def _first_model(self) -> str:
        try:
            models = self.client.models.list()
            names = [m.id for m in models.data]
        except self.openai.OpenAIError as exc:
            raise self._error(exc) from None
        except (AttributeError, TypeError, ValueError):
            raise PlannerError(f"{self.url}: malformed reply to /v1/models") from None
        if not names:
            raise PlannerError(f"{self.url}: the server lists no model")
        return names[0]

    def _detect(self) -> str:
        import urllib.request

        root = self.base[: -len("/v1")]

        def get(path):
            try:
                with urllib.request.urlopen(root + path, timeout=5) as r:
                    return json.loads(r.read().decode("utf-8", "replace") or "null")
            except Exception:
                return None

        if get("/api/version") is not None:
            return "ollama"
        models = get("/v1/models") or {}
        owners = {str(m.get("owned_by", "")).lower() for m in models.get("data", []) if isinstance(m, dict)}
        if "vllm" in owners:
            return "vllm"
        if get("/props") is not None or owners & {"llamacpp", "me"}:
            return "llama.cpp"  # llama.cpp's server (/props) or llama-cpp-python's ("me")
        return "plain"

    # --- one answer ------------------------------------------------------------------------------
    def answer(self, messages: list[dict], choices: list[str] | None, max_tokens: int = 128) -> str:
        """The assistant's reply to ``messages``, constrained to ``choices`` where the server can."""
        kw: dict = {"model": self.model, "messages": messages, "temperature": 0.0,
                    "max_tokens": max_tokens}
        ollama = False
        if choices:
            if self.server == "vllm":
                kw["extra_body"] = {"structured_outputs": {"choice": choices}}
            elif self.server == "llama.cpp":
                kw["extra_body"] = {"grammar": gbnf(choices)}
            elif self.server == "ollama":
                ollama = True
                kw["response_format"] = {"type": "json_schema", "json_schema": {
                    "name": "answer", "schema": {"type": "object", "required": ["answer"],
                                                 "properties": {"answer": {"type": "string", "enum": choices}}}}}
        try:
            reply = self.client.chat.completions.create(**kw)
        except self.openai.OpenAIError as exc:
            raise self._error(exc) from None
        try:
            text = reply.choices[0].message.content
        except (AttributeError, IndexError, TypeError):
            text = None
        if not isinstance(text, str):
            raise PlannerError(f"{self.url}: malformed reply (no message content)")
        if ollama:
            try:
                text = json.loads(text)["answer"]
            except (ValueError, KeyError, TypeError):
                pass  # validated by the caller like any answer
        return str(text).strip()
