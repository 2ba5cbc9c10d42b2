"""A service answer that rmw_fastrtps drops reaches the node's log as one WARN line each time
(rclpy raises it as a RuntimeWarning, which Python prints as two lines, once per source line)."""

import warnings

from conveyor_twin.nodes.node_main import log_lost_answers


class _Logger:
    def __init__(self):
        self.lines: list[str] = []

    def warning(self, text: str) -> None:
        self.lines.append(text)


def _lose_an_answer() -> None:
    warnings.warn("failed to send response (timeout)", RuntimeWarning, stacklevel=1)


def test_each_lost_answer_is_one_warn_line_of_the_node():
    logger, shown = _Logger(), []
    with warnings.catch_warnings():
        warnings.showwarning = lambda *a, **k: shown.append(a)
        log_lost_answers(logger)
        _lose_an_answer()
        _lose_an_answer()
    assert len(logger.lines) == 2 and shown == []
    assert logger.lines[0].startswith(
        "a service's answer was lost (failed to send response (timeout)): the client had not"
    )
    assert "\n" not in logger.lines[0]


def test_other_warnings_are_shown_as_before():
    logger, shown = _Logger(), []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, *a, **k: shown.append(str(message))
        log_lost_answers(logger)
        warnings.warn("something else", RuntimeWarning, stacklevel=1)
    assert shown == ["something else"] and logger.lines == []
