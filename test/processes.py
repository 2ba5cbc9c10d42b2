"""Process handling shared by the tests that start nodes."""
import signal
import subprocess


def stop_process(proc: subprocess.Popen, timeout_s: float = 20.0) -> int:
    """SIGINT (as ros2 launch sends), then SIGKILL after ``timeout_s``; the exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode
