"""A server of drive/start and sim/step (std_srvs/Trigger) that carries out every request but
loses the answer to the first of each, as rmw_fastrtps does when it has not yet matched the
client's response reader ("failed to send response (timeout)"). Each answer says which request it
is; at SIGINT the counts are printed, one ``SERVICE REQUESTS`` line each."""

import signal

import rclpy
from std_srvs.srv import Trigger

from conveyor_twin.nodes.executor import InlineExecutor


def lossy_service(node, name: str, counts: dict[str, int]):
    counts[name] = 0

    def callback(request, response):
        counts[name] += 1
        response.success, response.message = True, f"request {counts[name]}"
        return response

    service = node.create_service(Trigger, name, callback)
    send = service.send_response

    def send_all_but_the_first(response, header):
        if counts[name] > 1:
            send(response, header)

    service.send_response = send_all_but_the_first


def main() -> None:
    signal.signal(signal.SIGINT, lambda signum, frame: None)  # rclpy's handler ends the spin
    rclpy.init()
    node = rclpy.create_node("lossy_trigger_server")
    counts: dict[str, int] = {}
    for name in ("drive/start", "sim/step"):
        lossy_service(node, name, counts)
    executor = InlineExecutor()
    executor.add_node(node)
    print("serving", flush=True)
    try:
        executor.spin()
    except Exception:  # the context shut down by SIGINT
        pass
    finally:
        for name, n in counts.items():
            print(name, n, flush=True)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
