"""A server that carries out every request but loses the answer to the first of each service,
as rmw_fastrtps does when it has not yet matched the client's response reader ("failed to send
response (timeout)"): the std_srvs/Trigger services of :data:`TRIGGERS` (each answer says which
request it is), and the parameter services of /lossy_sim, whose get_parameters and
set_parameters lose their first answers (every name a double: feed_mass_kg 1.5 and the others 0.25
until set). At SIGINT the counts are printed, one ``SERVICE REQUESTS`` line each."""

import signal

import rclpy
from rcl_interfaces.msg import ParameterType, ParameterValue, SetParametersResult
from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    GetParameterTypes,
    ListParameters,
    SetParameters,
    SetParametersAtomically,
)
from std_srvs.srv import Trigger

from conveyor_twin.nodes.executor import InlineExecutor

SIM_FQN = "/lossy_sim"
#: the Triggers whose repeat would change the twin again: a client must send them once
NOT_REPEATABLE = ("drive/reset_fault", "sim/reset", "sim/step")
#: every Trigger served: a repeatable one, then those
TRIGGERS = ("drive/start", *NOT_REPEATABLE)


def lossy_service(node, srv_type, name: str, answer, counts: dict[str, int]):
    counts[name] = 0

    def callback(request, response):
        counts[name] += 1
        return answer(request, response, counts[name])

    service = node.create_service(srv_type, name, callback)
    send = service.send_response

    def send_all_but_the_first(response, header):
        if counts[name] > 1:
            send(response, header)

    service.send_response = send_all_but_the_first


def trigger_answer(request, response, n: int):
    response.success, response.message = True, f"request {n}"
    return response


#: the parameters of /lossy_sim that were set, by name
SET_VALUES: dict[str, ParameterValue] = {}


def parameters_answer(request, response, n: int):
    response.values = [
        SET_VALUES.get(name)
        or ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE,
            double_value=1.5 if name == "feed_mass_kg" else 0.25,
        )
        for name in request.names
    ]
    return response


def set_answer(request, response, n: int):
    for parameter in request.parameters:
        SET_VALUES[parameter.name] = parameter.value
    response.results = [SetParametersResult(successful=True) for _ in request.parameters]
    return response


def _unused_answer(request, response):
    return response


def main() -> None:
    signal.signal(signal.SIGINT, lambda signum, frame: None)  # rclpy's handler ends the spin
    rclpy.init()
    node = rclpy.create_node("lossy_trigger_server")
    counts: dict[str, int] = {}
    for name in TRIGGERS:
        lossy_service(node, Trigger, name, trigger_answer, counts)
    lossy_service(node, GetParameters, f"{SIM_FQN}/get_parameters", parameters_answer, counts)
    lossy_service(node, SetParameters, f"{SIM_FQN}/set_parameters", set_answer, counts)
    # the rest of a node's parameter services, for a parameter client to find them all
    for srv_type, name in (
        (ListParameters, "list_parameters"),
        (DescribeParameters, "describe_parameters"),
        (GetParameterTypes, "get_parameter_types"),
        (SetParametersAtomically, "set_parameters_atomically"),
    ):
        node.create_service(srv_type, f"{SIM_FQN}/{name}", _unused_answer)
    executor = InlineExecutor()
    executor.add_node(node)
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
