"""Headless screenshot of a prrt recording, taken once the viewer has loaded all of it.

    tools/view.sh --shot FILE.rrd OUT.png [WIDTHxHEIGHT] [SECONDS]

`rerun --screenshot-to` shoots after the first frames: a large recording is then half loaded (the
time cursor at an early iteration) and the viewer's start-up notifications cover the side panels.
Here the viewer runs headless, gets SECONDS (default 20) to load the file and let its notifications
fade, and the screenshot is requested over its gRPC port. Needs a Vulkan driver; Mesa's
software rasteriser (Debian: mesa-vulkan-drivers) does without a GPU.
"""

import os
import socket
import subprocess
import sys
import time

from rerun.experimental import ViewerClient


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    rrd, out = sys.argv[1], os.path.abspath(sys.argv[2])
    size = sys.argv[3] if len(sys.argv) > 3 else "1280x720"
    wait = float(sys.argv[4]) if len(sys.argv) > 4 else 20.0
    port = free_port()
    viewer = subprocess.Popen(
        [os.path.join(os.path.dirname(sys.executable), "rerun"), rrd,
         "--headless", "--window-size", size, "--port", str(port), "--hide-welcome-screen"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        time.sleep(wait)
        client = ViewerClient(f"rerun+http://127.0.0.1:{port}/proxy")
        client.save_screenshot(out)
        # The viewer writes the file on its next frame.
        for _ in range(100):
            try:
                with open(out, "rb") as f:
                    if len(f.read(8)) == 8:
                        break
            except FileNotFoundError:
                pass
            time.sleep(0.1)
        else:
            print(f"error: the viewer wrote no {out}", file=sys.stderr)
            return 1
    finally:
        viewer.terminate()
        viewer.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
