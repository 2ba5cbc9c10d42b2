"""ROS names as rcl judges them: the rule a bad node or topic name breaks, in one line, before a
client or a subscription is made of it (rclpy would raise with a traceback then)."""

from __future__ import annotations


def _rcl():
    # rclpy's public validators raise a three-line message (the name, a caret under the fault);
    # the implementation they call gives the rule alone
    from rclpy.impl.implementation_singleton import rclpy_implementation

    return rclpy_implementation


def node_name_error(node: str, namespace: str) -> str | None:
    """Why ``node`` (relative to ``namespace``, or absolute) cannot name a node, or None."""
    rcl = _rcl()
    error = rcl.rclpy_get_validation_error_for_node_name(node.rpartition("/")[2])
    if error is None and "/" in node:  # the namespace part: as rcl checks a full name
        fqn = node if node.startswith("/") else f"{namespace}/{node}"
        error = rcl.rclpy_get_validation_error_for_full_topic_name(fqn)
    return None if error is None else error[0]


def topic_name_error(topic: str, namespace: str) -> str | None:
    """Why ``topic`` (relative to ``namespace``, or absolute) cannot name a topic, or None."""
    rcl = _rcl()
    error = rcl.rclpy_get_validation_error_for_topic_name(topic)
    if error is None:
        try:  # any node name does: '~' expands to it
            full = rcl.rclpy_expand_topic_name(topic, "node", namespace or "/")
        except ValueError as exc:
            # an unknown substitution ('{foo}'): rcl's text names the topic again, then the rule,
            # then its own source line
            return str(exc).split(" is invalid: ", 1)[-1].rsplit(", at ", 1)[0]
        error = rcl.rclpy_get_validation_error_for_full_topic_name(full)
    return None if error is None else error[0]
