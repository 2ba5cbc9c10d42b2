"""A process that ran the physics ends without the interpreter's last collection
(conveyor_twin/process_exit.py): the objects alive at exit are frozen, so no cycle is walked."""

import subprocess
import sys

# a reference cycle whose finalizer says so when the collector frees it
CYCLE = """
import sys
class Node:
    def __del__(self, write=sys.stderr.write):  # bound now: at exit the module may be torn down
        write("collected\\n")
a, b = Node(), Node()
a.other, b.other = b, a
del a, b
"""


def _stderr(code: str) -> str:
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    return run.stderr


def test_without_it_the_last_collection_walks_the_cycles_left_at_exit():
    assert "collected" in _stderr("import gc; gc.disable()" + CYCLE)


def test_a_process_that_skips_it_leaves_them_to_the_operating_system():
    code = "import gc; gc.disable()\nfrom conveyor_twin.process_exit import skip_final_collection"
    assert "collected" not in _stderr(code + "\nskip_final_collection()" + CYCLE)


def test_every_conveyor_twin_command_skips_it_and_still_says_its_piece():
    code = "import gc; gc.disable()" + CYCLE + "\nfrom conveyor_twin.cli.main import main\n"
    code += "sys.exit(main(['--version']))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.startswith("conveyor-twin ")
    assert "collected" not in run.stderr


def test_every_node_skips_it_even_when_it_ends_on_a_refused_parameter():
    code = "import gc; gc.disable()" + CYCLE + "\nfrom conveyor_twin.nodes import node_main\n"
    code += "from conveyor_twin.params.sim import SIM_PARAMS\n"
    code += "node_main.run('sim_node', SIM_PARAMS, None, "
    code += "['sim_node', '--ros-args', '--params-file', '/nonexistent/twin.yaml'])"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "sim_node: error:" in run.stderr
    assert "collected" not in run.stderr


def test_a_sweep_worker_skips_it_so_that_its_pool_closes_at_once():
    """The sweep waits for its workers to end; a worker's job leaves a cycle behind (the
    collector off, so that only the exit could free it), and the worker's exit leaves it be."""
    job = "import gc; gc.disable()" + CYCLE
    code = "import functools\nfrom conveyor_twin.sweep.backends import ProcessBackend\n"
    code += "backend = ProcessBackend(1)\n"
    code += f"backend.submit(functools.partial(exec, {job!r}, {{}}), None, lambda get: get())\n"
    code += "backend.close()\n"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "collected" not in run.stderr
