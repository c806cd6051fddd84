"""The compiled LALR tables are cached (``grammar.parser.build_parser``): a missing cache is
built and written, a current one is loaded, and a stale or broken one is rebuilt, never used."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

from grammar import parse
from grammar.parser import build_parser, cache_file

FORMULAS = ["G[0,inf) !obs & F[0,50] (green & F[0,20] blue)", "p U[1,2) q", "X !(a | b)",
            r"$\lozenge_{[0,50]} \mathsf{green}$"]


def _loads(caplog: pytest.LogCaptureFixture) -> list[str]:
    return [r.getMessage() for r in caplog.records if r.name == "lark"]


def _parse_with(parser: object, text: str) -> object:
    from grammar import parser as module

    saved = module._parser
    module._parser = lambda: parser  # type: ignore[assignment]
    try:
        return parse(text)
    finally:
        module._parser = saved


def test_missing_then_current_then_broken(tmp_path: Path,
                                          caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.DEBUG, logger="lark")
    lark_logger = logging.getLogger("lark")
    lark_logger.propagate, saved = True, lark_logger.propagate
    try:
        text = (Path(__file__).resolve().parents[2] / "grammar" / "mitl.lark").read_text(
            encoding="utf-8")
        path = Path(str(cache_file(text, [tmp_path])))
        assert path.parent == tmp_path and not path.exists()
        first = build_parser([tmp_path])  # missing: built, then saved
        assert path.is_file() and any("Saving" in m for m in _loads(caplog))
        caplog.clear()
        second = build_parser([tmp_path])  # current: loaded
        assert any("Loading" in m for m in _loads(caplog))
        assert not any("Saving" in m for m in _loads(caplog))
        for text_ in FORMULAS:
            assert _parse_with(second, text_) == _parse_with(first, text_)
        path.write_bytes(b"0" * 64 + b"\n" + path.read_bytes()[65:200])  # stale digest, torn
        caplog.clear()
        third = build_parser([tmp_path])  # rebuilt and saved again
        assert any("Saving" in m for m in _loads(caplog))
        for text_ in FORMULAS:
            assert _parse_with(third, text_) == _parse_with(first, text_)
    finally:
        lark_logger.propagate = saved


def test_another_grammar_or_version_uses_another_file(tmp_path: Path) -> None:
    a = cache_file("start: X", [tmp_path])
    b = cache_file("start: Y", [tmp_path])
    assert a and b and a != b


def test_no_writable_folder_means_no_cache(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert cache_file("start: X", [blocked / "sub"]) is False
    assert cache_file("start: X", [blocked / "sub", tmp_path]) != False  # noqa: E712


def test_a_folder_this_user_may_not_look_into_is_passed_over(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # Another user's ``__pycache__`` (mode 0700): looking for the file in it raises
    # PermissionError (simulated: root may look anywhere); the next folder serves.
    theirs, mine = tmp_path / "theirs", tmp_path / "mine"
    is_file = Path.is_file

    def guarded(self: Path) -> bool:
        if self.parent == theirs:
            raise PermissionError(13, "Permission denied", str(self))
        return is_file(self)

    monkeypatch.setattr(Path, "is_file", guarded)
    found = cache_file("start: X", [theirs, mine])
    assert isinstance(found, str) and Path(found).parent == mine
