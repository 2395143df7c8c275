"""``~/reset_alarms`` (``std_srvs/srv/Trigger``): the one service both monitor nodes offer.

It releases latched ERRORs (``alarm.latch``). It is offered in every lifecycle state, like the
lifecycle services, and says so when there is nothing to release because the node is unconfigured.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.node import Node
from std_srvs.srv import Trigger

__all__ = ["offer_reset_alarms"]


def offer_reset_alarms(node: Node, configured: Callable[[], bool], release: Callable[[], int]) -> None:
    """Offer ``~/reset_alarms`` on ``node``: ``release()`` returns how many latched alarms it released."""

    def reset(_request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if not configured():
            response.success, response.message = False, "unconfigured: no alarm to release"
            return response
        count = release()
        response.success = True
        response.message = f"released {count} latched alarm(s); each clears once its condition has cleared"
        return response

    node.create_service(Trigger, "~/reset_alarms", reset)
