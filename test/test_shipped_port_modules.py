"""The test modules that start `conveyor-twin up` are among conftest's SHIPPED_PORT_MODULES, the
modules that take turns on one xdist worker: `up` listens on its shipped ports (Modbus 5020, the
Rerun ports), and two such modules on two workers at once would meet as "Address already in use".
(The modules that run installed nodes on their defaults are in the list too; their commands do not
show in their text, so only `up` is checked.)"""

import re
from pathlib import Path

from conftest import SHIPPED_PORT_MODULES

TEST_DIR = Path(__file__).resolve().parent
#: `up` as the command of a command line: the string "up" followed by one of its options (a
#: sweep's "--mode", "up" is followed by something else)
UP_COMMAND = re.compile(r'"up",\s*"--')
#: modules whose `up` never listens on the shipped ports, and why
EXEMPT = {
    # its twins take --port-offset (twin_pair.py); its own `up` is refused before it starts
    # anything (the namespace is taken)
    "test_several_twins.py",
}


def modules_running_up() -> set[str]:
    return {
        path.name
        for path in TEST_DIR.glob("test_*.py")
        if UP_COMMAND.search(path.read_text(encoding="utf-8"))
    }


def test_every_module_that_runs_up_takes_its_turn_on_the_shipped_ports():
    running_up = modules_running_up()
    # the pattern finds the modules it is meant for (or this test would pass on nothing)
    assert {"test_up_scenario.py", "test_fault_children.py"} <= running_up
    missing = sorted(running_up - SHIPPED_PORT_MODULES - EXEMPT)
    assert not missing, f"add {missing} to SHIPPED_PORT_MODULES in test/conftest.py"


def test_every_listed_module_exists():
    listed = SHIPPED_PORT_MODULES | EXEMPT
    assert sorted(m for m in listed if not (TEST_DIR / m).is_file()) == []
